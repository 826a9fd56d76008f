// A pipe that wakes a thread sleeping in zmq::poll: poll its read end ({nullptr, fd[0], ZMQ_POLLIN});
// any thread may wake() it. Wakes that come while one is pending merge into one.
#pragma once

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

#include <fcntl.h>
#include <unistd.h>

namespace tilecast::transport {

struct WakePipe {
  int fd[2] = {-1, -1};
  explicit WakePipe(const char* owner) {
    if (::pipe2(fd, O_NONBLOCK | O_CLOEXEC) != 0)
      throw std::runtime_error(std::string(owner) + ": pipe: " + std::strerror(errno));
  }
  WakePipe(const WakePipe&) = delete;
  WakePipe& operator=(const WakePipe&) = delete;
  ~WakePipe() {
    ::close(fd[0]);
    ::close(fd[1]);
  }
  void wake() const {
    const char b = 1;
    [[maybe_unused]] const auto n = ::write(fd[1], &b, 1);  // full (EAGAIN): a wake is pending anyway
  }
  void drain() const {
    char buf[256];
    while (::read(fd[0], buf, sizeof buf) > 0) {
    }
  }
};

}  // namespace tilecast::transport
