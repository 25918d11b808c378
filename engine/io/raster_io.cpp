#include "engine/io/raster_io.h"

#include "engine/error.h"
#include "engine/io/gdal_backend.h"
#include "engine/io/geotiff.h"
#include "engine/io/raster_util.h"

#include <stb_image.h>

#include <dlfcn.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <type_traits>

#include <unistd.h>

#ifndef VANTAGE_GDAL_MODULE_BUILD_PATH
#define VANTAGE_GDAL_MODULE_BUILD_PATH ""
#endif
#ifndef VANTAGE_GDAL_MODULE_INSTALL_RELATIVE_PATH
#define VANTAGE_GDAL_MODULE_INSTALL_RELATIVE_PATH ""
#endif

namespace vantage {

namespace fs = std::filesystem;
using raster_util::fmtDouble;

namespace {

void checkReadable(const std::string& path) {
    if (path.empty()) throw InputError("raster file name is empty");
    std::error_code ec;
    fs::file_status st = fs::status(path, ec);
    if (ec || !fs::exists(st)) throw InputError(path + ": no such file");
    if (!fs::is_directory(st) && ::access(path.c_str(), R_OK) != 0) {
        int err = errno;
        throw InputError(path + ": cannot read: " + std::strerror(err));
    }
}

// ---- the GDAL module ----------------------------------------------------------------------------
// Looked for, in order: $VANTAGE_GDAL_MODULE; libvantage_gdal.so beside the running executable,
// then in ../lib from it (the build tree: bin/ and lib/); the installed layout relative to the
// executable (`cmake --install`, the .deb: bin/ -> lib/vantage/); the build tree's path compiled in.
// Loaded once (RTLD_LOCAL: GDAL's symbols stay inside it) and kept for the process lifetime; a
// failure is reported each time a raster needs it, naming what was tried.
const gdal_backend::Api& gdalModule(const std::string& why) {
    struct Loaded {
        const gdal_backend::Api* api = nullptr;
        std::string error;
    };
    static const Loaded loaded = [] {
        Loaded l;
        std::vector<std::string> candidates;
        if (const char* env = std::getenv("VANTAGE_GDAL_MODULE"); env && *env) candidates.emplace_back(env);
        std::error_code ec;
        const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
        if (!ec) {
            candidates.push_back((exe.parent_path() / "libvantage_gdal.so").string());
            candidates.push_back((exe.parent_path().parent_path() / "lib" / "libvantage_gdal.so").string());
            if (*VANTAGE_GDAL_MODULE_INSTALL_RELATIVE_PATH)
                candidates.push_back((exe.parent_path() / VANTAGE_GDAL_MODULE_INSTALL_RELATIVE_PATH).lexically_normal().string());
        }
        if (*VANTAGE_GDAL_MODULE_BUILD_PATH) candidates.emplace_back(VANTAGE_GDAL_MODULE_BUILD_PATH);
        std::string tried;
        for (const std::string& c : candidates) {
            if (!fs::exists(c, ec)) {
                tried += (tried.empty() ? "" : ", ") + c + " (absent)";
                continue;
            }
            void* h = ::dlopen(c.c_str(), RTLD_NOW | RTLD_LOCAL);
            if (!h) {
                const char* e = ::dlerror();
                tried += (tried.empty() ? "" : ", ") + c + " (" + (e ? e : "dlopen failed") + ")";
                continue;
            }
            using Entry = const gdal_backend::Api* (*)();
            auto entry = reinterpret_cast<Entry>(::dlsym(h, gdal_backend::kEntryPoint));
            const gdal_backend::Api* api = entry ? entry() : nullptr;
            if (!api || api->version != gdal_backend::kApiVersion) {
                tried += (tried.empty() ? "" : ", ") + c + " (not a vantage GDAL module of this version)";
                continue;
            }
            l.api = api;
            return l;
        }
        l.error = "the GDAL module libvantage_gdal.so was not found or could not be loaded (tried " +
                  (tried.empty() ? std::string("nothing") : tried) + "; set VANTAGE_GDAL_MODULE to its path)";
        return l;
    }();
    if (!loaded.api) throw InputError(why + ": " + loaded.error);
    return *loaded.api;
}

}  // namespace

// ---- coordinates --------------------------------------------------------------------------------

glm::dvec2 cellCentre(const RasterInfo& info, int col, int row) {
    const double* gt = info.geoTransform;
    const double c = col + 0.5, r = row + 0.5;
    return {gt[0] + c * gt[1] + r * gt[2], gt[3] + c * gt[4] + r * gt[5]};
}

glm::dvec2 pixelOf(const RasterInfo& info, double x, double y) {
    const double* gt = info.geoTransform;
    const double det = raster_util::determinant(gt);
    if (det == 0.0 || !std::isfinite(det))
        throw InputError((info.path.empty() ? std::string("raster") : info.path) + ": degenerate geotransform");
    const double dx = x - gt[0], dy = y - gt[3];
    // [gt1 gt2; gt4 gt5] (c, r) = (dx, dy)
    return {(gt[5] * dx - gt[2] * dy) / det, (gt[1] * dy - gt[4] * dx) / det};
}

glm::ivec2 cellOf(const RasterInfo& info, int nx, int ny, double x, double y) {
    const glm::dvec2 p = pixelOf(info, x, y);
    const double c = std::floor(p.x), r = std::floor(p.y);
    if (!(c >= 0.0 && c < double(nx) && r >= 0.0 && r < double(ny))) {
        // Extent from the four corners (handles south-up and rotated rasters).
        const double* gt = info.geoTransform;
        double xs[4], ys[4];
        const int cc[4] = {0, nx, 0, nx}, rr[4] = {0, 0, ny, ny};
        for (int k = 0; k < 4; ++k) {
            xs[k] = gt[0] + cc[k] * gt[1] + rr[k] * gt[2];
            ys[k] = gt[3] + cc[k] * gt[4] + rr[k] * gt[5];
        }
        const auto [x0, x1] = std::minmax_element(xs, xs + 4);
        const auto [y0, y1] = std::minmax_element(ys, ys + 4);
        throw InputError("point (" + raster_util::fmtDouble(x) + ", " + raster_util::fmtDouble(y) + ") is outside the raster" +
                         (info.path.empty() ? std::string() : " " + info.path) + ", which covers X " +
                         raster_util::fmtDouble(*x0) + " .. " + raster_util::fmtDouble(*x1) + ", Y " + raster_util::fmtDouble(*y0) + " .. " +
                         raster_util::fmtDouble(*y1));
    }
    return {int(c), int(r)};
}

// ---- reading ------------------------------------------------------------------------------------

Dem readDem(const std::string& path, int decodeThreads) {
    checkReadable(path);
    if (std::optional<Dem> fast = geotiff::readGeoTiff(path, decodeThreads)) {
        raster_util::checkGeoTransform(path, fast->info.geoTransform);
        return std::move(*fast);
    }
    Dem dem;
    const std::string err = gdalModule(path).readDem(path, decodeThreads, dem);
    if (!err.empty()) throw InputError(err);
    return dem;
}

std::string resolveCrsWkt(const RasterInfo& info) {
    if (!info.crsWkt.empty() || !info.geoTiffKeys) return info.crsWkt;
    std::string wkt;
    const std::string err = gdalModule(info.path).crsWkt(info.path, wkt);
    if (!err.empty()) throw InputError(err);
    return wkt;
}

Dem readPngHeightmap(const std::string& path, double cellSize, double verticalScale) {
    if (!(cellSize > 0.0) || !std::isfinite(cellSize))
        throw InputError(path + ": PNG heightmap cell size must be a positive number of metres, got " +
                         raster_util::fmtDouble(cellSize));
    if (!std::isfinite(verticalScale))
        throw InputError(path + ": PNG heightmap vertical scale must be finite, got " + raster_util::fmtDouble(verticalScale));
    checkReadable(path);
    std::error_code ec;
    if (fs::is_directory(path, ec)) throw InputError(path + ": is a directory, expected a PNG file");

    std::ifstream in(path, std::ios::binary);
    if (!in) {
        int e = errno;
        throw InputError(path + ": cannot open: " + std::strerror(e));
    }
    std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw InputError(path + ": read error");
    static const unsigned char kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (bytes.size() < 8 || std::memcmp(bytes.data(), kSig, 8) != 0)
        throw InputError(path + ": not a PNG file (bad signature)");
    if (bytes.size() > std::size_t(std::numeric_limits<int>::max()))
        throw InputError(path + ": file too large for a PNG heightmap");
    // The chunks (length, type, data, CRC) up to IEND must lie within the file: stb_image
    // allocates what a chunk declares before reading it (fuzz_png_heightmap: an IDAT declaring
    // 1 GB in a 90-byte file).
    for (std::size_t at = 8;;) {
        if (bytes.size() - at < 12)
            throw InputError(path + ": truncated PNG (no IEND chunk; " + std::to_string(bytes.size() - at) +
                             " bytes left at byte " + std::to_string(at) + ")");
        const std::size_t length = std::size_t(bytes[at]) << 24 | std::size_t(bytes[at + 1]) << 16 |
                                   std::size_t(bytes[at + 2]) << 8 | std::size_t(bytes[at + 3]);
        const std::string type(reinterpret_cast<const char*>(bytes.data() + at + 4), 4);
        if (length > bytes.size() - at - 12)
            throw InputError(path + ": PNG chunk '" + type + "' at byte " + std::to_string(at) + " declares " +
                             std::to_string(length) + " bytes, the file has " + std::to_string(bytes.size() - at - 12) +
                             " left (truncated or corrupt file)");
        at += 12 + length;
        if (type == "IEND") break;
    }

    const int len = int(bytes.size());
    int w = 0, h = 0, comp = 0;
    if (!stbi_info_from_memory(bytes.data(), len, &w, &h, &comp))
        throw InputError(path + ": cannot read the PNG header (" +
                         std::string(stbi_failure_reason() ? stbi_failure_reason() : "unknown") + ")");
    if (w <= 0 || h <= 0) throw InputError(path + ": empty PNG image");
    if (std::size_t(w) * std::size_t(h) > kMaxRasterCells)
        throw InputError(path + ": " + std::to_string(w) + " x " + std::to_string(h) + " pixels is too large");
    const bool sixteen = stbi_is_16_bit_from_memory(bytes.data(), len) != 0;
    // A header can declare far more pixels than the file holds (stb_image would allocate them
    // all before finding the data missing). Deflate expands at most 1032:1, so the rows (a filter
    // byte each, then the samples of the image's channels) cannot exceed 1032 times the file.
    const std::size_t channelBytes = std::size_t(std::max(comp, 1)) * (sixteen ? 2 : 1);
    const std::size_t declared = std::size_t(h) * (1 + std::size_t(w) * channelBytes);
    if (declared > 1032 * bytes.size() + 4096)
        throw InputError(path + ": the PNG header declares " + std::to_string(w) + " x " + std::to_string(h) +
                         " pixels, more than its " + std::to_string(bytes.size()) +
                         " bytes can hold (truncated or corrupt file)");

    Dem dem;
    dem.info.path = path;
    dem.info.driver = "PNG";
    const double gt[6] = {0.0, cellSize, 0.0, 0.0, 0.0, -cellSize};
    std::copy(gt, gt + 6, dem.info.geoTransform);
    Heightfield& f = dem.field;
    f.nx = w;
    f.ny = h;
    f.cellX = f.cellY = cellSize;
    f.z.resize(f.count());
    int rw = 0, rh = 0, rc = 0;
    // One grey channel, 8 or 16 bits (stb_image allocates; the unique_ptr frees).
    auto convert = [&](auto* raw) {
        using T = std::remove_pointer_t<decltype(raw)>;
        std::unique_ptr<T, void (*)(void*)> px(raw, stbi_image_free);
        if (!px || rw != w || rh != h)
            throw InputError(path + ": cannot decode the PNG (" +
                             std::string(stbi_failure_reason() ? stbi_failure_reason() : "unknown") +
                             "; truncated or corrupt file?)");
        for (std::size_t i = 0; i < f.count(); ++i) f.z[i] = float(double(px.get()[i]) * verticalScale);
    };
    if (sixteen) convert(stbi_load_16_from_memory(bytes.data(), len, &rw, &rh, &rc, 1));
    else convert(stbi_load_from_memory(bytes.data(), len, &rw, &rh, &rc, 1));
    return dem;
}

Dem readDemOrHeightmap(const std::string& path, double pngCellSize, double pngVerticalScale, int decodeThreads) {
    if (raster_util::lowerExtension(path) == ".png") return readPngHeightmap(path, pngCellSize, pngVerticalScale);
    return readDem(path, decodeThreads);
}

// ---- writing ------------------------------------------------------------------------------------

RasterFormat rasterFormatFor(const std::string& path) {
    const std::string ext = raster_util::lowerExtension(path);
    if (ext == ".tif" || ext == ".tiff") return RasterFormat::GeoTiff;
    if (ext == ".asc") return RasterFormat::AsciiGrid;
    if (ext == ".png") return RasterFormat::Png;
    throw InputError(path + ": unknown raster extension '" + ext + "', expected .tif, .tiff, .asc or .png");
}
namespace {

template <class T>
constexpr gdal_backend::BandType bandTypeOf() {
    if constexpr (std::is_same_v<T, float>) return gdal_backend::BandType::Float32;
    if constexpr (std::is_same_v<T, std::uint8_t>) return gdal_backend::BandType::Byte;
    if constexpr (std::is_same_v<T, std::uint16_t>) return gdal_backend::BandType::UInt16;
    if constexpr (std::is_same_v<T, std::uint32_t>) return gdal_backend::BandType::UInt32;
}

// GeoTIFF without scale/offset through libtiff when the CRS allows (geotiff.h), else GDAL.
void writeBand(const std::string& path, RasterFormat fmt, const RasterInfo& info, int nx, int ny,
               const gdal_backend::Band& band) {
    if (fmt == RasterFormat::GeoTiff && !band.scale && !band.offset) {
        using gdal_backend::BandType;
        const geotiff::SampleType st = band.type == BandType::Byte     ? geotiff::SampleType::UInt8
                                       : band.type == BandType::UInt16 ? geotiff::SampleType::UInt16
                                       : band.type == BandType::UInt32 ? geotiff::SampleType::UInt32
                                                                       : geotiff::SampleType::Float32;
        if (geotiff::writeGeoTiff(path, info, nx, ny, st, band.data, band.noData)) {
            // A side file of an older raster of this name would override what was just written.
            std::error_code ec;
            fs::remove(path + ".aux.xml", ec);
            return;
        }
    }
    const std::string err = gdalModule(path).writeRaster(path, fmt, info, nx, ny, band);
    if (!err.empty()) throw InputError(err);
}

void checkShape(const std::string& path, int nx, int ny, std::size_t size) {
    if (nx <= 0 || ny <= 0)
        throw InputError(path + ": cannot write an empty raster (" + std::to_string(nx) + " x " +
                         std::to_string(ny) + ")");
    if (size != std::size_t(nx) * std::size_t(ny))
        throw InputError(path + ": " + std::to_string(size) + " values for a " + std::to_string(nx) + " x " +
                         std::to_string(ny) + " raster");
}

template <class T>
void writeIntegerRaster(const std::string& path, const RasterInfo& info, int nx, int ny, const std::vector<T>& data,
                        std::optional<double> noData) {
    const RasterFormat fmt = rasterFormatFor(path);
    checkShape(path, nx, ny, data.size());
    gdal_backend::Band spec;
    spec.noData = noData;
    if (fmt != RasterFormat::Png) {
        spec.type = bandTypeOf<T>();
        spec.data = data.data();
        writeBand(path, fmt, info, nx, ny, spec);
        return;
    }
    double maxV = data.empty() ? 0.0 : double(*std::max_element(data.begin(), data.end()));
    if (noData) {
        if (!(*noData >= 0.0 && *noData == std::floor(*noData)))
            throw InputError(path + ": nodata value " + fmtDouble(*noData) + " cannot be stored in a PNG");
        maxV = std::max(maxV, *noData);
    }
    if (maxV <= 255.0) {
        std::vector<std::uint8_t> px(data.begin(), data.end());
        spec.type = gdal_backend::BandType::Byte;
        spec.data = px.data();
        writeBand(path, fmt, info, nx, ny, spec);
    } else if (maxV <= 65535.0) {
        std::vector<std::uint16_t> px(data.begin(), data.end());
        spec.type = gdal_backend::BandType::UInt16;
        spec.data = px.data();
        writeBand(path, fmt, info, nx, ny, spec);
    } else {
        throw InputError(path + ": values up to " + fmtDouble(maxV) +
                         " do not fit a 16-bit PNG; write a .tif or .asc instead");
    }
}

}  // namespace

void writeRaster(const std::string& path, const RasterInfo& info, int nx, int ny, const std::vector<float>& data,
                 double noData) {
    const RasterFormat fmt = rasterFormatFor(path);
    checkShape(path, nx, ny, data.size());
    gdal_backend::Band spec;
    if (fmt != RasterFormat::Png) {
        std::vector<float> out(data);
        const float nd = float(noData);
        for (float& v : out)
            if (std::isnan(v)) v = nd;
        spec.type = gdal_backend::BandType::Float32;
        spec.data = out.data();
        spec.noData = noData;
        writeBand(path, fmt, info, nx, ny, spec);
        return;
    }
    // PNG: integers when they fit, else 16-bit quantization with scale/offset.
    bool integral = true, anyNan = false, anyValid = false;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (float v : data) {
        if (std::isnan(v)) {
            anyNan = true;
            continue;
        }
        anyValid = true;
        lo = std::min(lo, double(v));
        hi = std::max(hi, double(v));
        if (v != std::floor(v)) integral = false;
    }
    if (!anyValid) lo = hi = 0.0;
    if (integral && lo >= 0.0 && hi <= 254.0) {
        std::vector<std::uint8_t> px(data.size());
        for (std::size_t i = 0; i < data.size(); ++i) px[i] = std::isnan(data[i]) ? 255 : std::uint8_t(data[i]);
        spec.type = gdal_backend::BandType::Byte;
        spec.data = px.data();
        if (anyNan) spec.noData = 255.0;
        writeBand(path, fmt, info, nx, ny, spec);
    } else if (integral && lo >= 0.0 && hi <= 65534.0) {
        std::vector<std::uint16_t> px(data.size());
        for (std::size_t i = 0; i < data.size(); ++i) px[i] = std::isnan(data[i]) ? 65535 : std::uint16_t(data[i]);
        spec.type = gdal_backend::BandType::UInt16;
        spec.data = px.data();
        if (anyNan) spec.noData = 65535.0;
        writeBand(path, fmt, info, nx, ny, spec);
    } else {
        const double range = hi - lo;
        const double scale = range > 0.0 ? range / 65534.0 : 1.0;
        const double offset = lo - scale;  // stored 1 -> lo, 65535 -> hi
        std::vector<std::uint16_t> px(data.size());
        for (std::size_t i = 0; i < data.size(); ++i) {
            if (std::isnan(data[i])) {
                px[i] = 0;
            } else {
                double q = range > 0.0 ? std::round((double(data[i]) - lo) / range * 65534.0) : 0.0;
                px[i] = std::uint16_t(1.0 + std::clamp(q, 0.0, 65534.0));
            }
        }
        spec.type = gdal_backend::BandType::UInt16;
        spec.data = px.data();
        spec.noData = 0.0;
        spec.scale = scale;
        spec.offset = offset;
        writeBand(path, fmt, info, nx, ny, spec);
    }
}

void writeRaster(const std::string& path, const RasterInfo& info, int nx, int ny, const std::vector<std::uint8_t>& data,
                 std::optional<double> noData) {
    writeIntegerRaster(path, info, nx, ny, data, noData);
}
void writeRaster(const std::string& path, const RasterInfo& info, int nx, int ny,
                 const std::vector<std::uint16_t>& data, std::optional<double> noData) {
    writeIntegerRaster(path, info, nx, ny, data, noData);
}
void writeRaster(const std::string& path, const RasterInfo& info, int nx, int ny,
                 const std::vector<std::uint32_t>& data, std::optional<double> noData) {
    writeIntegerRaster(path, info, nx, ny, data, noData);
}

}  // namespace vantage
