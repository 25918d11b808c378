// The InputError a call throws, for tests that check its field and reason (FAIL when it throws
// none).
#pragma once

#include "engine/error.h"

#include <doctest/doctest.h>

#include <functional>

namespace vantage::testing {

inline InputError inputErrorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e;
    }
    FAIL("no InputError thrown");
    return InputError("");
}

}  // namespace vantage::testing
