// Invariant checks stop the program and say what broke, with both values.
#include <catch2/catch.hpp>

#include <csignal>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include "core/check.hpp"

namespace {

// Runs `body` in a child process; returns how it ended and what it wrote to stderr.
template <class Body> std::pair<int, std::string> inChild(Body body) {
  int pipeFds[2];
  REQUIRE(pipe(pipeFds) == 0);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::signal(SIGABRT, SIG_DFL);  // the test framework's handler would report the abort as its own
    dup2(pipeFds[1], STDERR_FILENO);
    close(pipeFds[0]);
    body();
    _exit(0);
  }
  close(pipeFds[1]);
  std::string err;
  char buf[256];
  for (ssize_t n; (n = read(pipeFds[0], buf, sizeof buf)) > 0;) err.append(buf, std::size_t(n));
  close(pipeFds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return {status, err};
}

}  // namespace

TEST_CASE("a failed check aborts, naming the expression, both values and the place", "[engine][check]") {
  const auto [status, err] = inChild([] {
    const int pixels = 3, expected = 4;
    TILECAST_CHECK_EQ(pixels, expected);
  });
  CHECK(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGABRT);
  CHECK_THAT(err, Catch::Contains("check failed: pixels == expected") && Catch::Contains("(3 vs 4)") &&
                      Catch::Contains("test_check.cpp"));
  const auto [plainStatus, plainErr] = inChild([] { TILECAST_CHECK(1 + 1 == 3); });
  CHECK(WIFSIGNALED(plainStatus));
  CHECK_THAT(plainErr, Catch::Contains("check failed: 1 + 1 == 3"));
}

TEST_CASE("a check that holds does nothing", "[engine][check]") {
  const auto [status, err] = inChild([] {
    TILECAST_CHECK_LE(2, 2);
    TILECAST_CHECK(true);
    TILECAST_DCHECK_LT(1, 2);
  });
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(err.empty());
}
