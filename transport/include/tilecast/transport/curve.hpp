/// @file
/// CURVE keys and their certificate files (ZeroMQ's format, as CZMQ's zcert and pyzmq's
/// zmq.auth write and read them), for servers that admit only known viewers (docs/SECURITY.md).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace tilecast::transport {

/// A CURVE key pair, each key 40 characters of Z85. A public certificate has no secret key.
struct CurveKeyPair {
  std::string publicKey;
  std::string secretKey;  ///< empty when read from a public certificate
};

/// How a server encrypts and whom it admits.
struct CurveServerOptions {
  CurveKeyPair key;                      ///< the server's own pair (its secret key is needed)
  std::filesystem::path allowDirectory;  ///< every NAME.pub in it is a client that may connect
};

/// How a client encrypts and which server it trusts.
struct CurveClientOptions {
  CurveKeyPair key;             ///< the client's own pair (its secret key is needed)
  std::string serverPublicKey;  ///< the server's public key: a server without it is not talked to
};

/// True if the ZeroMQ library was built with CURVE (libsodium).
bool curveAvailable();
/// A new random pair. Throws std::runtime_error if CURVE is not available.
CurveKeyPair generateCurveKeyPair();
/// Writes STEM.key (both keys; created with mode 0600) and STEM.pub (the public key). Refuses
/// to overwrite either file. Throws std::runtime_error naming the file.
void writeCurveCertificates(const std::filesystem::path& stem, const CurveKeyPair& keys);
/// Reads a certificate (public or secret). Throws std::runtime_error naming the file and what
/// is wrong (no public-key line, a key that is not 40 characters of Z85, ...).
CurveKeyPair readCurveCertificate(const std::filesystem::path& file);
/// The public keys of every *.pub certificate directly in `directory`. Throws
/// std::runtime_error if the directory cannot be read or a certificate is malformed.
std::vector<std::string> readAllowedKeys(const std::filesystem::path& directory);

}  // namespace tilecast::transport
