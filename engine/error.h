// Errors the engine reports for bad input (observer outside the grid or inside an occluder, a
// malformed scene, invalid options, ...). Messages name the file/line/field and what was expected;
// the command line prints them on stderr and exits non-zero.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace vantage {

struct InputError : std::runtime_error {
    // what() is `message`, and so is `reason`.
    explicit InputError(const std::string& message, std::string failedField = {})
        : std::runtime_error(message), field(std::move(failedField)), reason(message) {}
    // An error about one named input: what() is "<name>: <reason>" ("observer height: expected a
    // finite number, got nan"); a caller that names the input its own way ("--observer-height")
    // writes that name and `reason`.
    InputError(std::string failedField, const std::string& name, std::string why)
        : std::runtime_error(name + ": " + why), field(std::move(failedField)), reason(std::move(why)) {}

    // Which input failed, so that callers can name it in their own terms (a command-line option,
    // a panel widget) without reading the message: an option's member name ("observerHeight",
    // "sweepLines", ...: checkOptions in engine/terrain.h and engine/visibility.h; "method" for
    // the method parsers), "observer" (checkObserver in engine/visibility.h, checkObserverCell in
    // engine/terrain.h), "dem" or "phi" (an input array that does not fit its grid), a key of a
    // heightfield source ("file", "crop": engine/io/heightfield_source.h), or a scene file's JSON
    // path ("occluders[1].radius": engine/io/scene.h). Empty when the error is about no single
    // input (a missing file, a JSON syntax error).
    std::string field;
    // what() without the name of the input when one was given apart (the constructor above);
    // else what() itself.
    std::string reason;
};

}  // namespace vantage
