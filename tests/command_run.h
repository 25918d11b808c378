// Running a command line from a test with its stdout and stderr captured (the CLI tests).
#pragma once

#include "tests/temp_dir.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <sys/wait.h>

namespace vantage::testing {

// The whole file (empty when it cannot be read).
inline std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// 'path' for the shell (the tests' paths have no quotes in them).
inline std::string q(const std::string& path) { return "'" + path + "'"; }

struct CommandRun {
    int rc = -1;  // the exit status; -1 when killed by a signal
    std::string out, err;
};

// Runs `cmd` through the shell, stdin from /dev/null, stdout and stderr captured in files of
// `tmp` (removed afterwards).
inline CommandRun runShell(const TempDir& tmp, const std::string& cmd) {
    const std::string o = tmp / ".stdout", e = tmp / ".stderr";
    const std::string full = cmd + " >" + q(o) + " 2>" + q(e) + " </dev/null";
    const int status = std::system(full.c_str());
    CommandRun r;
    r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(o);
    r.err = slurp(e);
    std::filesystem::remove(o);
    std::filesystem::remove(e);
    return r;
}

#ifdef VANTAGE_BINARY
// `vantage viewshed ARGS`.
inline CommandRun runViewshed(const TempDir& tmp, const std::string& args) {
    return runShell(tmp, q(VANTAGE_BINARY) + " viewshed " + args);
}
#endif

}  // namespace vantage::testing
