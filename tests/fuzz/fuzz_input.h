// The fuzz targets' shared part: the loaders read files, so each input is written to a file in
// a private temporary directory (one per process, removed at exit) and the loader runs on that.
// An InputError is the loader refusing a bad file, as it must; any other exception, a crash, a
// sanitizer report, a timeout or an allocation over libFuzzer's -malloc_limit_mb is a finding.
#pragma once

#include "engine/error.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace vantage::fuzz {

class InputDir {
public:
    InputDir() {
        std::string tmpl = (std::filesystem::temp_directory_path() / "vantage_fuzz_XXXXXX").string();
        if (!::mkdtemp(tmpl.data())) std::abort();
        dir_ = tmpl;
    }
    ~InputDir() {
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }
    // Writes `size` bytes to NAME in the directory; returns its path.
    std::string write(const std::string& name, const std::uint8_t* data, std::size_t size) const {
        const std::string path = (dir_ / name).string();
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
        return path;
    }
    const std::filesystem::path& path() const { return dir_; }

private:
    std::filesystem::path dir_;
};

inline InputDir& inputDir() {
    static InputDir dir;  // (a fuzz target's process-wide scratch directory)
    return dir;
}

// Runs f(); an InputError is the expected refusal of a bad input.
template <class F>
void expectCleanError(F&& f) {
    try {
        f();
    } catch (const InputError&) {
    }
}

}  // namespace vantage::fuzz
