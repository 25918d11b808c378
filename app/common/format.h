// printf-style formatting into a std::string, for the reports the commands and the viewer print.
// (Points and numbers at a grid's precision: engine/format.h; elapsed milliseconds:
// engine/timing.h.)
#pragma once

#include <string>

namespace vantage::common {

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace vantage::common
