// Parsing of the values a person types (command-line options, the viewer's fields): numbers,
// comma-separated lists of numbers ("1,2.5,3"), grid resolutions ("N" or "NX,NY[,NZ]"), cell
// pairs ("COL,ROW"), the fields of a line of a points file. One place for the command line
// (app/cli) and the viewer (app/gui). Every error is an InputError whose message starts with the
// option's name ("--observer: ...") and whose field is that name.
#pragma once

#include <glm/glm.hpp>

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace vantage::common {

// Without leading and trailing blanks (spaces, tabs, '\r').
std::string_view trim(std::string_view s);
// "a, b,c" -> {"a", "b", "c"} (each part trimmed; "" -> {""}).
std::vector<std::string_view> splitCommas(std::string_view s);
// The fields of one line of a points/observers file: separated by spaces, tabs, '\r' and/or
// commas (empty fields are skipped).
std::vector<std::string_view> splitFields(std::string_view line);

// A whole string as a finite double (std::from_chars; a leading '+' allowed, no trailing junk).
// False otherwise.
bool parseNumber(std::string_view text, double& out);

// One finite number (blanks around it allowed): "<option>: expected a finite number, got "..."".
double parseNumberOption(std::string_view option, std::string_view text);
// "A,B,..." -> minCount..maxCount finite numbers: "<option>: ... expected <expected>, got ...".
std::vector<double> parseNumberList(std::string_view option, std::string_view text, std::size_t minCount,
                                    std::size_t maxCount, const std::string& expected);
// "1,2.5,3" -> `dim` numbers (the rest 0): "<option>: expected D comma-separated numbers (the
// scene is DD), got ...".
glm::dvec3 parseVectorOption(std::string_view option, std::string_view text, int dim);
// "X,Y" -> two numbers; `what` names them in the message ("X,Y").
glm::dvec2 parsePairOption(std::string_view option, std::string_view text, const char* what);
// "COL,ROW" -> two whole numbers (a raster cell).
glm::ivec2 parseCellOption(std::string_view option, std::string_view text);
// "N" or "NX,NY[,NZ]" -> nodes per axis (each >= 2, at most Grid<3>::kMaxNodes in all; the axes
// past `dim` are 1).
glm::ivec3 parseResolutionOption(std::string_view option, std::string_view text, int dim);

}  // namespace vantage::common
