// Outputs under failure (issue 13, "A long session"): a full disk, a file size limit and a kill
// during the write leave the previous file whole (or no file), never a torn one, and a failed
// write says which file and why (engine/io/atomic_file.h: a temporary file renamed over the
// destination only once complete).
//
// The full disk is a small tmpfs mounted in a private mount namespace (`unshare -rm`: no root
// needed where user namespaces are allowed, nothing visible outside the command); where that is
// not possible the case is skipped with a message. The size limit (`ulimit -f`, EFBIG) needs
// nothing.
#include "binary_sandbox.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

using vantage::testing::readText;
using vantage::testing::Result;
using vantage::testing::Sandbox;
using vantage::testing::writeText;
namespace fs = std::filesystem;

namespace {

const std::string kCity = std::string(VANTAGE_SOURCE_DIR) + "/assets/scenes/default_city.json";
const std::string kDem = std::string(VANTAGE_SHARED_DIR) + "/data/dems/N42E001_filled_utm31n_90m.tif";

// Runs a /bin/sh script in the sandbox's directory; stdout and stderr captured.
Result sh(const Sandbox& box, const std::string& script) {
    writeText(box / ".script", script);
    const std::string cmd = "cd '" + box.dir.string() + "' && sh ./.script > .stdout 2> .stderr";
    const int status = std::system(cmd.c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = readText(box / ".stdout");
    r.err = readText(box / ".stderr");
    for (const char* f : {".script", ".stdout", ".stderr"}) fs::remove(box / f);
    return r;
}

// One output and the command that writes it (V stands for the vantage binary, F for the
// directory the output goes to).
struct Output {
    std::string name;     // the output file
    std::string command;  // shell fragment
    std::vector<std::string> files;  // every file the command writes (name first)
};

std::vector<Output> outputs(bool withDem) {
    std::vector<Output> o = {
        {"psi.raw", "\"$V\" solve '" + kCity + "' --out \"$F/psi.raw\"", {"psi.raw", "psi.json"}},
        {"psi.vtk", "\"$V\" solve '" + kCity + "' --out \"$F/psi.vtk\"", {"psi.vtk"}},
        {"ml.vtk", "\"$V\" solve '" + kCity + "' --method multilevel --out \"$F/ml.vtk\"", {"ml.vtk"}},
    };
    if (withDem)
        o.push_back({"vs.tif", "\"$V\" viewshed '" + kDem + "' --observer-cell 100,100 --mode height --out \"$F/vs.tif\"",
                     {"vs.tif"}});
    return o;
}

std::string binaryVar() { return "V='" VANTAGE_BINARY "'\n"; }

// The script's part after the command: exit code, then the directory's listing (hidden files
// too) and each output's content, between markers.
std::string report(const Output& o) {
    std::string s = "echo \"rc=$rc\"\necho '--ls'\nls -A \"$F\"\necho '--end'\n";
    for (const auto& f : o.files) s += "echo '--file " + f + "'\ncat \"$F/" + f + "\"\necho\necho '--end'\n";
    return s;
}

std::string section(const std::string& out, const std::string& marker) {
    const auto b = out.find(marker + "\n");
    if (b == std::string::npos) return "<missing>";
    const auto e = out.find("--end", b);
    return out.substr(b + marker.size() + 1, e == std::string::npos ? std::string::npos : e - b - marker.size() - 1);
}

// The checks common to a failed write: non-zero exit, the file and the reason named, the previous
// contents kept, no temporary file left.
void checkKept(const Output& o, const Result& r, const std::string& reason) {
    CAPTURE(o.command);
    CAPTURE(r.out);
    CAPTURE(r.err);
    CHECK(r.out.find("rc=1\n") != std::string::npos);
    CHECK(r.err.find(o.name) != std::string::npos);
    CHECK(r.err.find(reason) != std::string::npos);
    std::vector<std::string> sorted = o.files;
    std::sort(sorted.begin(), sorted.end());
    std::string listing;
    for (const auto& f : sorted) listing += f + "\n";
    CHECK(section(r.out, "--ls") == listing);  // the previous files, and nothing else
    for (const auto& f : o.files) CHECK(section(r.out, "--file " + f) == "previous " + f + "\n\n");
}

std::string writePrevious(const Output& o) {
    std::string s;
    for (const auto& f : o.files) s += "echo 'previous " + f + "' > \"$F/" + f + "\"\n";
    return s;
}

}  // namespace

TEST_CASE("a full disk (a 256 KiB tmpfs): the error names the output and says why, the previous file stays whole") {
    Sandbox box;
    // Can this machine mount a tmpfs in a private namespace?
    const Result probe = sh(box, "mkdir -p fs && unshare -rm sh -c 'mount -t tmpfs -o size=256k tmpfs fs && echo mounted'");
    if (probe.out.find("mounted") == std::string::npos) {
        MESSAGE("skipped: cannot mount a tmpfs in a private namespace here (unshare -rm): " << probe.err);
        return;
    }
    const bool withDem = fs::exists(kDem);
    if (!withDem) MESSAGE("../shared absent: the GeoTIFF output is not checked, only the volumes");
    for (const Output& o : outputs(withDem)) {
        // Inside the namespace: mount, put the previous outputs there, run, report.
        const std::string inner = binaryVar() + "F=fs\nmount -t tmpfs -o size=256k tmpfs fs || exit 3\n" + writePrevious(o) +
                                  o.command + "\nrc=$?\n" + report(o);
        writeText(box / "inner.sh", inner);
        const Result r = sh(box, "unshare -rm sh ./inner.sh");
        checkKept(o, r, "No space left on device");
    }
    // A small output on a disk already full: the --stats JSON.
    const Output stats{"s.json", "\"$V\" solve '" + kCity + "' --stats \"$F/s.json\"", {"s.json"}};
    const std::string inner = binaryVar() + "F=fs\nmount -t tmpfs -o size=256k tmpfs fs || exit 3\n" + writePrevious(stats) +
                              "dd if=/dev/zero of=fs/filler bs=4k 2> /dev/null\n" + stats.command +
                              "\nrc=$?\nrm fs/filler\n" + report(stats);
    writeText(box / "inner.sh", inner);
    checkKept(stats, sh(box, "unshare -rm sh ./inner.sh"), "No space left on device");
}

TEST_CASE("a file size limit (ulimit -f, EFBIG): the error names the output and says why, the previous file stays whole") {
    Sandbox box;
    const bool withDem = fs::exists(kDem);
    if (!withDem) MESSAGE("../shared absent: the GeoTIFF output is not checked, only the volumes");
    for (const Output& o : outputs(withDem)) {
        const std::string dir = "out_" + o.name;  // one directory per output: its listing is checked
        fs::create_directory(box / dir);
        // 64 blocks (32 or 64 KiB, by the shell's unit) is far below every output here; SIGXFSZ
        // ignored so that the write fails with EFBIG instead of killing the process.
        const std::string script = binaryVar() + "F=" + dir + "\n" + writePrevious(o) + "(ulimit -f 64; trap '' XFSZ; " + o.command +
                                   ")\nrc=$?\n" + report(o);
        checkKept(o, sh(box, script), "File too large");
    }
}

TEST_CASE("killed during the write (SIGKILL at 0 .. 90 ms): the output is the previous file or the new one, never torn") {
    if (!fs::exists(kDem)) {
        MESSAGE("skipped: ../shared absent (needs " << kDem << ")");
        return;
    }
    Sandbox box;
    // The previous output (another observer) and the complete new one, for reference.
    const std::string args = "viewshed '" + kDem + "' --mode height --threads 1 --out";
    REQUIRE(box.run(args + " previous.tif --observer-cell 300,300").code == 0);
    REQUIRE(box.run(args + " new.tif --observer-cell 100,100").code == 0);
    const std::string previous = readText(box / "previous.tif"), fresh = readText(box / "new.tif");
    REQUIRE(previous != fresh);
    int keptPrevious = 0, replaced = 0;
    for (int ms = 0; ms <= 90; ms += 3) {
        fs::copy_file(box / "previous.tif", box / "out.tif", fs::copy_options::overwrite_existing);
        const std::string script = binaryVar() + "\"$V\" " + args + " out.tif --observer-cell 100,100 > /dev/null 2>&1 &\n" +
                                   "p=$!\nsleep " + std::to_string(ms / 1000.0) + "\nkill -9 $p 2> /dev/null\nwait $p\n";
        sh(box, script);
        const std::string now = readText(box / "out.tif");
        CAPTURE(ms);
        CHECK((now == previous || now == fresh));
        keptPrevious += now == previous;
        replaced += now == fresh;
        // A SIGKILL cannot be cleaned up after: its temporary (".out.tif.tmp-XXXXXX") may remain,
        // hidden, beside the output; it is never the output itself.
        for (const auto& e : fs::directory_iterator(box.dir))
            if (e.path().filename().string().rfind(".out.tif.tmp-", 0) == 0) fs::remove(e.path());
    }
    MESSAGE("kills: the previous file kept " << keptPrevious << " times, the new file complete " << replaced << " times");
    CHECK(keptPrevious + replaced == 31);
}
