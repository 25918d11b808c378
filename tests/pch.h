// The precompiled header of the test files in a clang build (the sanitizer build of
// scripts/test; tests/CMakeLists.txt): headers most test files include, parsed once per build
// instead of once per file. With clang this takes about a third off a test file's compile under
// ASan (test_viewshed_cli 16.6 -> 10.7 s); GCC's precompiled headers saved nothing measurable
// (docs/building.md), so the GCC builds do not use it. Every test file still includes what it uses.
#include <doctest/doctest.h>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>
