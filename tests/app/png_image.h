// A PNG read back for checks in the GL tests (RGBA, 8 bits per channel, row 0 at the top).
#pragma once

#include <doctest/doctest.h>
#include <stb/stb_image.h>  // libstb (Debian) contains the implementation

#include <cstdint>
#include <filesystem>
#include <vector>

namespace vantage::testing {

struct Image {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;
    const std::uint8_t* at(int x, int y) const { return &rgba[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 4]; }
};

inline Image readPng(const std::filesystem::path& p) {
    Image img;
    int channels = 0;
    unsigned char* data = stbi_load(p.string().c_str(), &img.width, &img.height, &channels, 4);
    REQUIRE_MESSAGE(data != nullptr, "cannot read " << p.string());
    img.rgba.assign(data, data + std::size_t(img.width) * std::size_t(img.height) * 4);
    stbi_image_free(data);
    return img;
}

}  // namespace vantage::testing
