#include "tilecast/transport/curve.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <stdexcept>

#include <zmq.h>

namespace tilecast::transport {

namespace {

bool isZ85Key(const std::string& key) {
  if (key.size() != 40) return false;
  std::uint8_t raw[32];
  return zmq_z85_decode(raw, key.c_str()) != nullptr;
}

std::string header(const char* kind, const char* warning) {
  char when[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S", std::localtime(&now));
  return std::string("#   ****  Generated on ") + when + " by tilecast keygen  ****\n#   ZeroMQ CURVE " + kind +
         " Certificate\n" + warning + "\nmetadata\ncurve\n";
}

// Creates `file` for writing only if it does not exist, with `mode`, and writes `text`.
void writeNew(const std::filesystem::path& file, const std::string& text, mode_t mode) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL, mode);
  if (fd < 0)
    throw std::runtime_error(file.string() + ": cannot create (" + std::strerror(errno) +
                             (errno == EEXIST ? "; not overwriting a key" : "") + ")");
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      throw std::runtime_error(file.string() + ": cannot write (" + std::strerror(err) + ")");
    }
    done += std::size_t(n);
  }
  if (::close(fd) != 0) throw std::runtime_error(file.string() + ": cannot write (" + std::strerror(errno) + ")");
}

// The value of `name = "..."` on a certificate line, or nothing.
std::optional<std::string> valueOf(const std::string& line, const std::string& name) {
  std::size_t at = line.find_first_not_of(" \t");
  if (at == std::string::npos || line.compare(at, name.size(), name) != 0) return std::nullopt;
  at = line.find('=', at + name.size());
  if (at == std::string::npos) return std::nullopt;
  std::string v = line.substr(at + 1);
  const auto b = v.find_first_not_of(" \t\r"), e = v.find_last_not_of(" \t\r");
  if (b == std::string::npos) return std::string();
  v = v.substr(b, e - b + 1);
  if (v.size() >= 2 && v.front() == '"' && v.back() == '"') v = v.substr(1, v.size() - 2);
  return v;
}

}  // namespace

bool curveAvailable() { return zmq_has("curve") != 0; }

CurveKeyPair generateCurveKeyPair() {
  if (!curveAvailable()) throw std::runtime_error("CURVE is not available: ZeroMQ was built without libsodium");
  char pub[41], sec[41];
  if (zmq_curve_keypair(pub, sec) != 0) throw std::runtime_error(std::string("cannot make a key pair: ") + zmq_strerror(errno));
  return {pub, sec};
}

void writeCurveCertificates(const std::filesystem::path& stem, const CurveKeyPair& keys) {
  if (!isZ85Key(keys.publicKey) || !isZ85Key(keys.secretKey))
    throw std::runtime_error("writeCurveCertificates: both keys must be 40 characters of Z85");
  std::filesystem::path secret = stem, pub = stem;
  secret += ".key";
  pub += ".pub";
  if (std::filesystem::exists(pub)) throw std::runtime_error(pub.string() + ": exists; not overwriting a key");
  writeNew(secret,
           header("**Secret**", "#   DO NOT PROVIDE THIS FILE TO OTHER USERS nor change its permissions.\n") +
               "    public-key = \"" + keys.publicKey + "\"\n    secret-key = \"" + keys.secretKey + "\"\n",
           0600);
  writeNew(pub,
           header("Public", "#   Exchange securely, or use a secure mechanism to verify the contents\n"
                            "#   of this file after exchange.\n") +
               "    public-key = \"" + keys.publicKey + "\"\n",
           0644);
}

CurveKeyPair readCurveCertificate(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open the certificate");
  CurveKeyPair keys;
  std::string line;
  for (int n = 0; std::getline(in, line); ++n) {
    if (n > 1000) throw std::runtime_error(file.string() + ": not a certificate (too long)");
    if (auto v = valueOf(line, "public-key")) keys.publicKey = *v;
    if (auto v = valueOf(line, "secret-key")) keys.secretKey = *v;
  }
  if (keys.publicKey.empty()) throw std::runtime_error(file.string() + ": no public-key line: not a ZeroMQ certificate");
  if (!isZ85Key(keys.publicKey))
    throw std::runtime_error(file.string() + ": public-key: expected 40 characters of Z85");
  if (!keys.secretKey.empty() && !isZ85Key(keys.secretKey))
    throw std::runtime_error(file.string() + ": secret-key: expected 40 characters of Z85");
  return keys;
}

std::vector<std::string> readAllowedKeys(const std::filesystem::path& directory) {
  std::error_code ec;
  if (!std::filesystem::is_directory(directory, ec))
    throw std::runtime_error(directory.string() + ": not a directory of public certificates (NAME.pub)");
  std::vector<std::string> keys;
  for (const auto& entry : std::filesystem::directory_iterator(directory))
    if (entry.path().extension() == ".pub" && entry.is_regular_file())
      keys.push_back(readCurveCertificate(entry.path()).publicKey);
  std::sort(keys.begin(), keys.end());
  return keys;
}

}  // namespace tilecast::transport
