// Screenshots: numbered file names that never overwrite (screenshot_000001.png, ...), the
// options (transparent background, 1x / 2x / 4x scale, with or without the UI), and PNG encoding
// off the UI thread.
#pragma once

#include "app/render/image.h"

#include <future>
#include <string>
#include <vector>

namespace vantage::gui {

struct ScreenshotSettings {
    bool transparent = false;
    int scale = 1;           // 1, 2 or 4 times the window's framebuffer
    bool includeUi = false;  // the panel is not in the picture unless asked
    std::string directory = ".";
};

// Finds the next free name DIR/screenshot_NNNNNN.png, starting at `counter` (updated past it).
std::string nextScreenshotPath(const std::string& directory, int& counter);

// Writes PNGs on background threads; poll() reports finished ones.
class ScreenshotWriter {
public:
    ~ScreenshotWriter();  // waits for pending writes
    void write(std::string path, render::Image image);
    // Messages of writes finished since the last call ("wrote PATH" or the error).
    std::vector<std::string> poll();
    bool pending() const { return !jobs_.empty(); }
    std::size_t inFlight() const { return jobs_.size(); }  // writes not yet reported by poll()
    void waitAll();

private:
    struct Job {
        std::string path;
        std::future<std::string> error;  // "" on success
    };
    std::vector<Job> jobs_;
};

}  // namespace vantage::gui
