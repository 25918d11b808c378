// GeoTIFF through libtiff: see geotiff.h for what is read here and what is left to GDAL.
//
// GeoTIFF 1.1 (OGC 19-008r4) in brief: the GeoKeyDirectoryTag (34735) is a list of SHORTs,
// a header (version, revision, minor, key count) and then one (key id, tag location, count,
// value or index) quadruple per key; location 0 holds the value itself, 34736 indexes the
// GeoDoubleParamsTag, 34737 the GeoAsciiParamsTag. The raster-to-model transform is either
// ModelPixelScale (33550: Sx, Sy, Sz) with one ModelTiepoint (33922: I, J, K, X, Y, Z), i.e.
//     X = X_tie + (col - I) Sx,   Y = Y_tie - (row - J) Sy,
// or ModelTransformation (34264), a 4 x 4 row-major matrix. GDAL's geotransform is then
// (X_tie - I Sx, Sx, 0, Y_tie + J Sy, 0, -Sy), resp. (m[3], m[0], m[1], m[7], m[4], m[5]);
// for PixelIsPoint rasters (GTRasterTypeGeoKey 1025 = 2) GDAL moves the origin by half a cell,
// (gt0 - (gt1 + gt2)/2, gt3 - (gt4 + gt5)/2), since its geotransform is of cell corners.
#include "engine/io/geotiff.h"

#include "engine/error.h"
#include "engine/io/atomic_file.h"
#include "engine/io/raster_util.h"
#include "engine/parallel.h"

#include <tiffio.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <thread>
#include <vector>

namespace vantage::geotiff {

namespace fs = std::filesystem;

namespace {

constexpr ttag_t kTagModelPixelScale = 33550;
constexpr ttag_t kTagModelTiepoint = 33922;
constexpr ttag_t kTagModelTransformation = 34264;
constexpr ttag_t kTagGeoKeyDirectory = 34735;
constexpr ttag_t kTagGeoDoubleParams = 34736;
constexpr ttag_t kTagGeoAsciiParams = 34737;
constexpr ttag_t kTagGdalMetadata = 42112;
constexpr ttag_t kTagGdalNoData = 42113;

// Per-handle message sinks (libtiff >= 4.5): nothing is printed; the first error is kept.
struct Messages {
    std::string firstError;
};
int onError(TIFF*, void* user, const char*, const char* fmt, va_list ap) {
    auto* m = static_cast<Messages*>(user);
    if (m && m->firstError.empty()) {
        char buf[512];
        std::vsnprintf(buf, sizeof buf, fmt, ap);
        m->firstError = buf;
    }
    return 1;  // handled: not passed to the global handler
}
int onWarning(TIFF*, void*, const char*, const char*, va_list) { return 1; }

// A failed write: libtiff's message says where ("Write error at scanline N"), errno (taken right
// after the failing call) says why (no space left on the device, the file size limit).
[[noreturn]] void writeFailed(const std::string& path, const std::string& libtiffMessage, int err) {
    std::string why = libtiffMessage;
    if (err != 0) why += (why.empty() ? "" : ": ") + std::string(std::strerror(err));
    throw InputError(path + ": cannot write the GeoTIFF (" + why + ")");
}

struct TiffCloser {
    void operator()(TIFF* t) const {
        if (t) TIFFClose(t);
    }
};
using TiffPtr = std::unique_ptr<TIFF, TiffCloser>;

TiffPtr openTiff(const std::string& path, const char* mode, Messages& msgs) {
    TIFFOpenOptions* opts = TIFFOpenOptionsAlloc();
    if (!opts) return nullptr;
    TIFFOpenOptionsSetErrorHandlerExtR(opts, &onError, &msgs);
    TIFFOpenOptionsSetWarningHandlerExtR(opts, &onWarning, &msgs);
    TIFF* t = TIFFOpenExt(path.c_str(), mode, opts);
    TIFFOpenOptionsFree(opts);
    return TiffPtr(t);
}

// A custom tag's values, when present with the expected type (unknown tags are read by libtiff
// as anonymous fields that pass a count).
template <class T>
bool getArray(TIFF* t, ttag_t tag, TIFFDataType type, std::vector<T>& out) {
    const TIFFField* f = TIFFFindField(t, tag, TIFF_ANY);
    if (!f || !TIFFFieldPassCount(f) || TIFFFieldDataType(f) != type) return false;
    void* data = nullptr;
    std::uint32_t n = 0;
    if (TIFFFieldReadCount(f) == TIFF_VARIABLE2) {
        if (!TIFFGetField(t, tag, &n, &data)) return false;
    } else {
        std::uint16_t n16 = 0;
        if (!TIFFGetField(t, tag, &n16, &data)) return false;
        n = n16;
    }
    if (!data) return false;
    const T* p = static_cast<const T*>(data);
    out.assign(p, p + n);
    return true;
}

bool getAscii(TIFF* t, ttag_t tag, std::string& out) {
    // Registered without a count (GDAL's and libgeotiff's tag extenders, when they are loaded in
    // this process, do so for ASCII tags): a plain string.
    if (const TIFFField* f = TIFFFindField(t, tag, TIFF_ANY);
        f && TIFFFieldDataType(f) == TIFF_ASCII && !TIFFFieldPassCount(f)) {
        const char* text = nullptr;
        if (!TIFFGetField(t, tag, &text) || !text) return false;
        out = text;
        return true;
    }
    std::vector<char> chars;
    if (!getArray(t, tag, TIFF_ASCII, chars)) return false;
    out.assign(chars.begin(), std::find(chars.begin(), chars.end(), '\0'));
    return true;
}

// One GeoKey: its value (location 0) or the parameters it points to.
struct GeoKey {
    std::uint16_t location = 0, count = 0, value = 0;
};
struct KeyDirectory {
    std::vector<std::uint16_t> raw;
    const GeoKey* find(std::uint16_t id, GeoKey& tmp) const {
        if (raw.size() < 4) return nullptr;
        const std::size_t n = raw[3];
        for (std::size_t k = 0; k < n && 4 + 4 * k + 3 < raw.size(); ++k) {
            const std::uint16_t* e = &raw[4 + 4 * k];
            if (e[0] == id) {
                tmp = {e[1], e[2], e[3]};
                return &tmp;
            }
        }
        return nullptr;
    }
    std::optional<std::uint16_t> shortValue(std::uint16_t id) const {
        GeoKey k;
        const GeoKey* p = find(id, k);
        if (!p || p->location != 0) return std::nullopt;
        return p->value;
    }
    std::optional<double> doubleValue(std::uint16_t id, const std::vector<double>& params) const {
        GeoKey k;
        const GeoKey* p = find(id, k);
        if (!p || p->location != kTagGeoDoubleParams || p->count < 1 || p->value >= params.size()) return std::nullopt;
        return params[p->value];
    }
};

// Ellipsoid (a, 1/f) of the geographic CRS codes GDAL users meet most; nullopt otherwise.
std::optional<std::pair<double, double>> ellipsoidOf(std::uint16_t gcs) {
    switch (gcs) {
    case 4326: return std::pair{6378137.0, 298.257223563};    // WGS 84
    case 4269:                                                // NAD83
    case 4258:                                                // ETRS89
    case 4283: return std::pair{6378137.0, 298.257222101};    // GDA94 (all GRS 1980)
    case 4267: return std::pair{6378206.4, 294.9786982138982};  // NAD27 (Clarke 1866)
    default: return std::nullopt;
    }
}

// "<Item name=... sample="0" role="ROLE">VALUE</Item>" of GDAL_METADATA for band 1.
std::optional<std::string> metadataRole(const std::string& xml, const std::string& role) {
    const std::string needle = "role=\"" + role + "\"";
    for (std::size_t at = xml.find(needle); at != std::string::npos; at = xml.find(needle, at + 1)) {
        const std::size_t open = xml.rfind("<Item", at);
        const std::size_t gt = xml.find('>', at);
        const std::size_t close = xml.find("</Item>", gt);
        if (open == std::string::npos || gt == std::string::npos || close == std::string::npos) return std::nullopt;
        const std::string head = xml.substr(open, gt - open);
        if (head.find("sample=\"0\"") == std::string::npos) continue;
        return xml.substr(gt + 1, close - gt - 1);
    }
    return std::nullopt;
}

bool parseDouble(const std::string& s, double& v) {
    const char* b = s.c_str();
    char* e = nullptr;
    v = std::strtod(b, &e);
    if (e == b) return false;
    while (*e == ' ' || *e == '\t' || *e == '\r' || *e == '\n') ++e;
    return *e == '\0';
}

// Side files GDAL would read instead of (or on top of) the TIFF's own tags: world files, and a
// PAM .aux.xml that says anything beyond statistics (nodata, scale, offset, unit, CRS, ...).
bool sideFileOverrides(const std::string& path) {
    const fs::path p(path);
    const std::string stem = (p.parent_path() / p.stem()).string();
    std::error_code ec;
    for (const std::string& s : {stem + ".tfw", stem + ".tifw", stem + ".TFW", stem + ".wld"})
        if (fs::exists(s, ec)) return true;
    for (const std::string& s : {path + ".aux.xml", stem + ".aux.xml"}) {
        if (!fs::exists(s, ec)) continue;
        std::FILE* f = std::fopen(s.c_str(), "rb");
        if (!f) return true;
        std::string xml;
        char buf[4096];
        for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0 && xml.size() < (1u << 20);) xml.append(buf, n);
        std::fclose(f);
        for (const char* tag : {"<NoDataValue", "<Scale", "<Offset", "<UnitType", "<SRS", "<GeoTransform", "<GCPList",
                                "<PAMRasterBand band=\"2\"", "<Metadata domain"})
            if (xml.find(tag) != std::string::npos) return true;
    }
    return false;
}

template <class T>
void convertBlock(const void* src, std::size_t srcStride, float* dst, std::size_t dstStride, int w, int h) {
    for (int r = 0; r < h; ++r) {
        const T* s = static_cast<const T*>(src) + std::size_t(r) * srcStride;
        float* d = dst + std::size_t(r) * dstStride;
        for (int c = 0; c < w; ++c) d[c] = float(s[c]);
    }
}

enum class Kind { U8, U16, I16, U32, I32, F32, F64 };

void convertKind(Kind kind, const void* src, std::size_t srcStride, float* dst, std::size_t dstStride, int w, int rows) {
    switch (kind) {
    case Kind::U8: convertBlock<std::uint8_t>(src, srcStride, dst, dstStride, w, rows); break;
    case Kind::U16: convertBlock<std::uint16_t>(src, srcStride, dst, dstStride, w, rows); break;
    case Kind::I16: convertBlock<std::int16_t>(src, srcStride, dst, dstStride, w, rows); break;
    case Kind::U32: convertBlock<std::uint32_t>(src, srcStride, dst, dstStride, w, rows); break;
    case Kind::I32: convertBlock<std::int32_t>(src, srcStride, dst, dstStride, w, rows); break;
    case Kind::F32: convertBlock<float>(src, srcStride, dst, dstStride, w, rows); break;
    case Kind::F64: convertBlock<double>(src, srcStride, dst, dstStride, w, rows); break;
    }
}

// What parseHeader reads: the Dem without pixels, the sample kind and the value mapping, the blocks.
struct Header {
    Dem dem;
    Kind kind = Kind::F32;
    std::uint16_t bps = 0;
    double scale = 1.0, offset = 0.0, vertical = 1.0;
    bool tiled = false;
    std::uint32_t bw = 0, bh = 0;  // block (tile or strip) width and height
};

// Magic bytes (not a TIFF: not ours, no libtiff messages to silence) and side files GDAL would
// read: true when the fast path may read `path`.
bool mayRead(const std::string& path) {
    {  // Magic bytes first: not a TIFF, not ours (no libtiff messages to silence).
        std::FILE* f = std::fopen(path.c_str(), "rb");
        if (!f) return false;
        unsigned char m[4] = {0, 0, 0, 0};
        const std::size_t got = std::fread(m, 1, 4, f);
        std::fclose(f);
        const bool le = m[0] == 'I' && m[1] == 'I' && (m[2] == 42 || m[2] == 43) && m[3] == 0;
        const bool be = m[0] == 'M' && m[1] == 'M' && m[2] == 0 && (m[3] == 42 || m[3] == 43);
        if (got != 4 || !(le || be)) return false;
    }
    if (sideFileOverrides(path)) return false;

    return true;
}

// True when band 1's blocks lie inside the file and their bytes, at the codec's largest
// expansion, can hold the declared cells. libtiff computes missing byte counts from the image
// size, and a damaged header can declare far more cells than the file holds: fuzz_geotiff found a
// 220-byte file declaring 63248 x 16642 cells, for which the reader allocated 4.2 GB and spent
// 28 s before failing. Declined here instead (GDAL then words the error). The largest expansions:
// DEFLATE 1032:1 (a 258-byte match per 2 bits at best), LZW 4096:1 (one 9..12-bit code emits at
// most 4096 bytes), PackBits 64:1 (2 bytes emit at most 128); uncompressed 1:1. Other codecs are
// not bounded by ratio, only by the file.
bool blocksCanHold(TIFF* t, const Header& h, std::uint32_t nx, std::uint32_t ny) {
    struct stat st {};
    if (::fstat(TIFFFileno(t), &st) != 0 || st.st_size <= 0) return false;
    const std::uint64_t fileSize = std::uint64_t(st.st_size);
    const std::uint64_t across = (std::uint64_t(nx) + h.bw - 1) / h.bw, down = (std::uint64_t(ny) + h.bh - 1) / h.bh;
    const std::uint64_t blocks = across * down;  // of band 1 (plane 0 comes first)
    const std::uint64_t have = h.tiled ? std::uint64_t(TIFFNumberOfTiles(t)) : std::uint64_t(TIFFNumberOfStrips(t));
    std::uint64_t *offsets = nullptr, *counts = nullptr;
    if (blocks == 0 || have < blocks ||
        !TIFFGetField(t, h.tiled ? TIFFTAG_TILEOFFSETS : TIFFTAG_STRIPOFFSETS, &offsets) ||
        !TIFFGetField(t, h.tiled ? TIFFTAG_TILEBYTECOUNTS : TIFFTAG_STRIPBYTECOUNTS, &counts) || !offsets || !counts)
        return false;
    std::uint64_t stored = 0;
    for (std::uint64_t b = 0; b < blocks; ++b) {
        if (offsets[b] > fileSize || counts[b] > fileSize - offsets[b]) return false;
        stored += counts[b];
    }
    std::uint16_t compression = COMPRESSION_NONE;
    TIFFGetFieldDefaulted(t, TIFFTAG_COMPRESSION, &compression);
    std::uint64_t ratio = 0;  // 0: not bounded
    switch (compression) {
    case COMPRESSION_NONE: ratio = 1; break;
    case COMPRESSION_PACKBITS: ratio = 64; break;
    case COMPRESSION_LZW: ratio = 4096; break;
    case COMPRESSION_ADOBE_DEFLATE:
    case COMPRESSION_DEFLATE: ratio = 1032; break;
    default: break;
    }
    // The cells' bytes (a short last strip or partial edge tiles need no more than this).
    const std::uint64_t needed = std::uint64_t(nx) * ny * (h.bps / 8);
    return ratio == 0 || stored * ratio >= needed;
}

// Everything readGeoTiff decides before the pixels (readGeoTiff, BlockReader): nullopt declines.
std::optional<Header> parseHeader(TIFF* t) {
    std::uint32_t nx = 0, ny = 0;
    std::uint16_t spp = 1, bps = 0, format = SAMPLEFORMAT_UINT, photometric = PHOTOMETRIC_MINISBLACK,
                  planar = PLANARCONFIG_CONTIG;
    if (!TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &nx) || !TIFFGetField(t, TIFFTAG_IMAGELENGTH, &ny)) return std::nullopt;
    TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLESPERPIXEL, &spp);
    TIFFGetFieldDefaulted(t, TIFFTAG_BITSPERSAMPLE, &bps);
    TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLEFORMAT, &format);
    TIFFGetFieldDefaulted(t, TIFFTAG_PLANARCONFIG, &planar);
    if (!TIFFGetField(t, TIFFTAG_PHOTOMETRIC, &photometric)) photometric = PHOTOMETRIC_MINISBLACK;
    if (nx == 0 || ny == 0 || std::size_t(nx) * ny > kMaxRasterCells) return std::nullopt;  // GDAL words it
    if (photometric != PHOTOMETRIC_MINISBLACK) return std::nullopt;
    if (spp != 1 && planar != PLANARCONFIG_SEPARATE) return std::nullopt;
    Kind kind;
    if (format == SAMPLEFORMAT_UINT && bps == 8) kind = Kind::U8;
    else if (format == SAMPLEFORMAT_UINT && bps == 16) kind = Kind::U16;
    else if (format == SAMPLEFORMAT_INT && bps == 16) kind = Kind::I16;
    else if (format == SAMPLEFORMAT_UINT && bps == 32) kind = Kind::U32;
    else if (format == SAMPLEFORMAT_INT && bps == 32) kind = Kind::I32;
    else if (format == SAMPLEFORMAT_IEEEFP && bps == 32) kind = Kind::F32;
    else if (format == SAMPLEFORMAT_IEEEFP && bps == 64) kind = Kind::F64;
    else return std::nullopt;  // 1-bit, signed bytes (GDAL 3.6 reads them unsigned), complex, ...

    // Band metadata GDAL keeps in GDAL_METADATA: scale, offset, unit.
    double scale = 1.0, offset = 0.0, vertical = 1.0;
    std::string meta;
    if (getAscii(t, kTagGdalMetadata, meta)) {
        if (auto s = metadataRole(meta, "scale"); s && !(parseDouble(*s, scale) && std::isfinite(scale)))
            return std::nullopt;
        if (auto o = metadataRole(meta, "offset"); o && !(parseDouble(*o, offset) && std::isfinite(offset)))
            return std::nullopt;
        if (auto u = metadataRole(meta, "unittype")) vertical = raster_util::verticalUnitToMetres(*u);
    }

    Header h;
    Dem& dem = h.dem;
    RasterInfo& info = dem.info;
    info.driver = "GTiff";

    // Georeferencing.
    std::vector<double> pixelScale, tiepoints, transformation;
    getArray(t, kTagModelPixelScale, TIFF_DOUBLE, pixelScale);
    getArray(t, kTagModelTiepoint, TIFF_DOUBLE, tiepoints);
    getArray(t, kTagModelTransformation, TIFF_DOUBLE, transformation);
    KeyDirectory keys;
    std::vector<double> doubleParams;
    std::string asciiParams;
    const bool hasKeys = getArray(t, kTagGeoKeyDirectory, TIFF_SHORT, keys.raw);
    getArray(t, kTagGeoDoubleParams, TIFF_DOUBLE, doubleParams);
    getAscii(t, kTagGeoAsciiParams, asciiParams);
    if (hasKeys && (keys.raw.size() < 4 || keys.raw[0] != 1 || keys.raw.size() < 4 + 4 * std::size_t(keys.raw[3])))
        return std::nullopt;

    double* gt = info.geoTransform;
    if (transformation.size() == 16 && tiepoints.size() <= 6) {
        const double* m = transformation.data();
        const double g[6] = {m[3], m[0], m[1], m[7], m[4], m[5]};
        std::copy(g, g + 6, gt);
    } else if (tiepoints.size() == 6 && pixelScale.size() >= 2 && transformation.empty()) {
        const double sx = pixelScale[0], sy = pixelScale[1];
        const double g[6] = {tiepoints[3] - tiepoints[0] * sx, sx, 0.0, tiepoints[4] + tiepoints[1] * sy, 0.0, -sy};
        std::copy(g, g + 6, gt);
    } else if (!tiepoints.empty() || !transformation.empty() || !pixelScale.empty()) {
        return std::nullopt;  // GCPs or a partial set: GDAL's business
    }
    const bool georeferenced = !tiepoints.empty() || !transformation.empty();
    if (georeferenced && keys.shortValue(1025).value_or(1) == 2) {  // PixelIsPoint
        gt[0] -= 0.5 * (gt[1] + gt[2]);
        gt[3] -= 0.5 * (gt[4] + gt[5]);
    }
    for (int k = 0; k < 6; ++k)
        if (!std::isfinite(gt[k])) return std::nullopt;
    if (gt[1] * gt[5] - gt[2] * gt[4] == 0.0) return std::nullopt;  // GDAL words the error

    // Units of the geotransform, in metres.
    double unitX = 1.0, unitY = 1.0;
    if (hasKeys) {
        const std::uint16_t model = keys.shortValue(1024).value_or(0);
        if (model == 2) {  // geographic
            if (keys.shortValue(2054).value_or(9102) != 9102) return std::nullopt;  // not degrees
            std::optional<std::pair<double, double>> ell;
            auto a = keys.doubleValue(2057, doubleParams), invF = keys.doubleValue(2059, doubleParams);
            if (a && invF) ell = std::pair{*a, *invF};
            else if (auto gcs = keys.shortValue(2048)) ell = ellipsoidOf(*gcs);
            if (!ell || !(ell->first > 0.0) || !(ell->second >= 0.0)) return std::nullopt;
            const double latCentre = gt[3] + 0.5 * nx * gt[4] + 0.5 * ny * gt[5];
            if (!(latCentre >= -90.0 && latCentre <= 90.0)) return std::nullopt;  // GDAL path words it
            info.geographic = true;
            unitX = metresPerDegreeLongitude(latCentre, ell->first, ell->second);
            unitY = metresPerDegreeLatitude(latCentre, ell->first, ell->second);
        } else if (model == 1) {  // projected
            const auto lin = keys.shortValue(3076);
            if (!lin) return std::nullopt;  // units implied by the EPSG code: GDAL knows them
            if (*lin == 9001) unitX = unitY = 1.0;
            else if (*lin == 9002) unitX = unitY = 0.3048;
            else if (*lin == 9003) unitX = unitY = 1200.0 / 3937.0;
            else return std::nullopt;
        } else {
            return std::nullopt;  // geocentric or undefined model type
        }
        if (auto vu = keys.shortValue(4099); vu && *vu != 9001) return std::nullopt;
        auto k = std::make_shared<GeoTiffKeys>();
        k->directory = keys.raw;
        k->doubleParams = doubleParams;
        k->asciiParams = asciiParams;
        info.geoTiffKeys = std::move(k);
    }
    Heightfield& f = dem.field;
    f.cellX = std::hypot(gt[1] * unitX, gt[4] * unitY);
    f.cellY = std::hypot(gt[2] * unitX, gt[5] * unitY);
    if (!(f.cellX > 0.0 && f.cellY > 0.0 && std::isfinite(f.cellX) && std::isfinite(f.cellY))) return std::nullopt;

    std::string nodataText;
    if (getAscii(t, kTagGdalNoData, nodataText)) {
        double nd = 0.0;
        if (!parseDouble(nodataText, nd)) return std::nullopt;
        info.hasNoData = true;
        info.noData = nd;
    }

    f.nx = int(nx);
    f.ny = int(ny);
    h.kind = kind;
    h.bps = bps;
    h.scale = scale;
    h.offset = offset;
    h.vertical = vertical;
    h.tiled = TIFFIsTiled(t) != 0;
    h.bw = nx;
    if (h.tiled) {
        TIFFGetField(t, TIFFTAG_TILEWIDTH, &h.bw);
        TIFFGetField(t, TIFFTAG_TILELENGTH, &h.bh);
    } else {
        TIFFGetFieldDefaulted(t, TIFFTAG_ROWSPERSTRIP, &h.bh);
        h.bh = std::min(h.bh, ny);
    }
    if (h.bw == 0 || h.bh == 0) return std::nullopt;
    // Before anything of the declared size is allocated: the blocks must be able to hold it.
    if (!blocksCanHold(t, h, nx, ny)) return std::nullopt;
    return h;
}

// Nodata -> NaN, then scale, offset and unit (as raster_io's GDAL path), on converted samples.
// Branch-free when there is no transform (the common case), so that the loop vectorises:
// !isfinite(v) is written !(|v| <= FLT_MAX) (false for NaN too).
void mapValues(const RasterInfo& info, const Header& h, float* v, std::size_t n) {
    const float nd = info.hasNoData ? float(info.noData) : 0.0f;
    const bool useNd = info.hasNoData && !std::isnan(info.noData);
    const bool transform = h.scale != 1.0 || h.offset != 0.0 || h.vertical != 1.0;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float fmax = std::numeric_limits<float>::max();
    if (!transform) {
        for (std::size_t k = 0; k < n; ++k) {
            const float x = v[k];
            const bool bad = (useNd & (x == nd)) | !(std::fabs(x) <= fmax);
            v[k] = bad ? nan : x;
        }
        return;
    }
    for (std::size_t k = 0; k < n; ++k) {
        if ((useNd && v[k] == nd) || !std::isfinite(v[k])) v[k] = nan;
        else v[k] = float((h.offset + h.scale * double(v[k])) * h.vertical);
    }
}

// Samples of `kind` to heights: convertBlock then mapValues, in one pass when there is no
// transform (the same values: the float conversion, then the same nodata test).
template <class T>
void samplesToHeightsOf(const Header& h, const T* __restrict src, std::size_t n, float* __restrict dst) {
    const RasterInfo& info = h.dem.info;
    const float nd = info.hasNoData ? float(info.noData) : 0.0f;
    const bool useNd = info.hasNoData && !std::isnan(info.noData);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float fmax = std::numeric_limits<float>::max();
    for (std::size_t k = 0; k < n; ++k) {
        const float x = float(src[k]);
        const bool bad = (useNd & (x == nd)) | !(std::fabs(x) <= fmax);
        dst[k] = bad ? nan : x;
    }
}

void samplesToHeights(const Header& h, const void* src, std::size_t n, float* dst) {
    if (h.scale == 1.0 && h.offset == 0.0 && h.vertical == 1.0) {
        switch (h.kind) {
        case Kind::U8: return samplesToHeightsOf(h, static_cast<const std::uint8_t*>(src), n, dst);
        case Kind::U16: return samplesToHeightsOf(h, static_cast<const std::uint16_t*>(src), n, dst);
        case Kind::I16: return samplesToHeightsOf(h, static_cast<const std::int16_t*>(src), n, dst);
        case Kind::U32: return samplesToHeightsOf(h, static_cast<const std::uint32_t*>(src), n, dst);
        case Kind::I32: return samplesToHeightsOf(h, static_cast<const std::int32_t*>(src), n, dst);
        case Kind::F32: return samplesToHeightsOf(h, static_cast<const float*>(src), n, dst);
        case Kind::F64: return samplesToHeightsOf(h, static_cast<const double*>(src), n, dst);
        }
    }
    convertKind(h.kind, src, 0, dst, 0, int(n), 1);
    mapValues(h.dem.info, h, dst, n);
}

}  // namespace

std::optional<Dem> readGeoTiff(const std::string& path, int decodeThreads) {
    if (!mayRead(path)) return std::nullopt;

    Messages msgs;
    TiffPtr tif = openTiff(path, "r", msgs);
    if (!tif) return std::nullopt;
    TIFF* t = tif.get();

    std::optional<Header> hd = parseHeader(t);
    if (!hd) return std::nullopt;
    Dem dem = std::move(hd->dem);
    dem.info.path = path;
    const RasterInfo& info = dem.info;
    Heightfield& f = dem.field;
    const std::uint32_t nx = std::uint32_t(f.nx), ny = std::uint32_t(f.ny);
    const Kind kind = hd->kind;
    const std::uint16_t bps = hd->bps;
    const bool tiled = hd->tiled;
    const std::uint32_t bw = hd->bw, bh = hd->bh;

    // Pixels: blocks (tiles or strips) of band 1 decoded on several threads.
    try {
        f.z.resize(f.count());
    } catch (const std::bad_alloc&) {
        return std::nullopt;
    }
    const std::uint32_t across = (nx + bw - 1) / bw, down = (ny + bh - 1) / bh;
    const std::size_t blocks = std::size_t(across) * down;  // of band 1 (plane 0 comes first)
    const std::size_t blockBytes = std::size_t(bw) * bh * (bps / 8);
    const std::size_t want = decodeThreads == 0 ? std::size_t(parallel::resolveThreads(0)) : std::size_t(std::max(1, decodeThreads));
    const int T = int(std::max<std::size_t>(1, std::min({want, blocks, std::size_t(16)})));

    std::vector<char> ok(T, 1);
    parallel::runThreads(T, [&](int tid) {
        Messages local;
        TiffPtr own;
        TIFF* h = t;
        if (tid > 0) {
            own = openTiff(path, "r", local);
            if (!own) {
                ok[tid] = 0;
                return;
            }
            h = own.get();
        }
        std::vector<unsigned char> buf(blockBytes);
        for (std::size_t b = std::size_t(tid); b < blocks; b += std::size_t(T)) {
            const std::uint32_t bx = std::uint32_t(b % across) * bw, by = std::uint32_t(b / across) * bh;
            const tmsize_t got = tiled ? TIFFReadEncodedTile(h, std::uint32_t(b), buf.data(), tmsize_t(blockBytes))
                                       : TIFFReadEncodedStrip(h, std::uint32_t(b), buf.data(), tmsize_t(blockBytes));
            const int w = int(std::min(bw, nx - bx)), rows = int(std::min(bh, ny - by));
            // A strip may be short (the last one); a tile always decodes whole.
            const std::size_t need = tiled ? blockBytes : std::size_t(rows) * bw * (bps / 8);
            if (got < 0 || std::size_t(got) < need) {
                ok[tid] = 0;
                return;
            }
            convertKind(kind, buf.data(), bw, f.z.data() + std::size_t(by) * nx + bx, nx, w, rows);
        }
    });
    if (std::find(ok.begin(), ok.end(), 0) != ok.end() || !msgs.firstError.empty()) return std::nullopt;

    // Nodata -> NaN, then scale, offset and unit (as raster_io's GDAL path).
    mapValues(info, *hd, f.z.data(), f.z.size());
    return dem;
}

struct BlockReader::Impl {
    Messages msgs;  // before tif: libtiff's handlers point here until it is closed
    TiffPtr tif;
    Header h;
    std::vector<unsigned char> buf;  // one decoded block
};

std::unique_ptr<BlockReader> BlockReader::open(const std::string& path) {
    if (!mayRead(path)) return nullptr;
    auto impl = std::make_unique<Impl>();
    impl->tif = openTiff(path, "r", impl->msgs);
    if (!impl->tif) return nullptr;
    std::optional<Header> hd = parseHeader(impl->tif.get());
    if (!hd || !impl->msgs.firstError.empty()) return nullptr;
    impl->h = std::move(*hd);
    impl->h.dem.info.path = path;
    impl->buf.resize(std::size_t(impl->h.bw) * impl->h.bh * (impl->h.bps / 8));  // (its size: blockBytes)
    std::unique_ptr<BlockReader> r(new BlockReader);
    r->impl_ = std::move(impl);
    return r;
}

BlockReader::BlockReader() = default;
BlockReader::~BlockReader() = default;

const Dem& BlockReader::header() const { return impl_->h.dem; }
int BlockReader::blockWidth() const { return int(impl_->h.bw); }
int BlockReader::blockHeight() const { return int(impl_->h.bh); }

int BlockReader::sampleBytes() const { return impl_->h.bps / 8; }

void BlockReader::toHeights(const void* samples, std::size_t n, float* dst) const {
    samplesToHeights(impl_->h, samples, n, dst);
}

std::size_t BlockReader::blockBytes() const { return impl_->buf.size(); }

bool BlockReader::decodeBlock(int blockRow, int blockCol, void* dst) {
    Impl& m = *impl_;
    const Header& h = m.h;
    const std::uint32_t nx = std::uint32_t(h.dem.field.nx), ny = std::uint32_t(h.dem.field.ny);
    const std::uint32_t across = (nx + h.bw - 1) / h.bw, down = (ny + h.bh - 1) / h.bh;
    if (blockRow < 0 || std::uint32_t(blockRow) >= down || blockCol < 0 || std::uint32_t(blockCol) >= across) return false;
    const std::uint32_t index = std::uint32_t(blockRow) * across + std::uint32_t(blockCol);  // band 1: plane 0
    const std::size_t bytes = m.buf.size();
    const tmsize_t got = h.tiled ? TIFFReadEncodedTile(m.tif.get(), index, dst, tmsize_t(bytes))
                                 : TIFFReadEncodedStrip(m.tif.get(), index, dst, tmsize_t(bytes));
    // A strip may be short (the last one); a tile always decodes whole.
    const std::uint32_t rows = std::min(h.bh, ny - std::uint32_t(blockRow) * h.bh);
    const std::size_t need = h.tiled ? bytes : std::size_t(rows) * h.bw * (h.bps / 8);
    return got >= 0 && std::size_t(got) >= need && m.msgs.firstError.empty();
}

// The file StripWriter writes, as libtiff sees it (TIFFClientOpenExt): a descriptor written with
// pwrite at a position kept here. While `reserving`, a write only moves the position on (the
// file gets a hole there). StripWriter reserves every strip in row order when it opens, so libtiff
// lays the file out exactly as for strips written in order (header, strip 0, 1, ..., directory),
// and a strip's bytes, whenever they come, are written into its place. So the file's bytes do not
// depend on the order the rows were finished in: the streamed viewshed, the MPI ranks' gathered
// quadrants and the in-memory writer produce the same file.
struct ReservingFile {
    int fd = -1;  // owned: closed with the object
    std::uint64_t pos = 0, size = 0;
    bool reserving = false;

    ReservingFile() = default;
    ReservingFile(const ReservingFile&) = delete;
    ReservingFile& operator=(const ReservingFile&) = delete;
    ~ReservingFile() {
        if (fd >= 0) ::close(fd);
    }
};
ReservingFile& fileOf(thandle_t h) { return *static_cast<ReservingFile*>(static_cast<void*>(h)); }
tmsize_t rfRead(thandle_t h, void* buf, tmsize_t n) {
    ReservingFile& f = fileOf(h);
    const ssize_t got = ::pread(f.fd, buf, std::size_t(n), off_t(f.pos));
    if (got > 0) f.pos += std::uint64_t(got);
    return tmsize_t(got);
}
// pwrite all of `n` bytes at `at`; false (errno set) on failure.
bool pwriteAll(int fd, const unsigned char* p, std::size_t n, std::uint64_t at) {
    while (n > 0) {
        const ssize_t w = ::pwrite(fd, p, n, off_t(at));
        if (w < 0) {
            if (errno == EINTR) continue;
            return false;
        }
        if (w == 0) {
            errno = EIO;
            return false;
        }
        p += w;
        n -= std::size_t(w);
        at += std::uint64_t(w);
    }
    return true;
}
tmsize_t rfWrite(thandle_t h, void* buf, tmsize_t n) {
    ReservingFile& f = fileOf(h);
    if (!f.reserving && !pwriteAll(f.fd, static_cast<const unsigned char*>(buf), std::size_t(n), f.pos)) return -1;
    f.pos += std::uint64_t(n);
    f.size = std::max(f.size, f.pos);
    return n;
}
toff_t rfSeek(thandle_t h, toff_t off, int whence) {
    ReservingFile& f = fileOf(h);
    // libtiff passes negative offsets as their two's complement: unsigned wrap-around adds them.
    f.pos = whence == SEEK_SET ? off : whence == SEEK_CUR ? f.pos + off : f.size + off;
    return f.pos;
}
int rfClose(thandle_t) { return 0; }  // the descriptor is StripWriter's
toff_t rfSize(thandle_t h) { return fileOf(h).size; }
int rfMap(thandle_t, void**, toff_t*) { return 0; }
void rfUnmap(thandle_t, void*, toff_t) {}

struct StripWriter::Impl {
    AtomicFile out;  // the temporary file libtiff writes; renamed over `path` on commit
    Messages msgs;   // before tif: libtiff's handlers point here until it is closed
    ReservingFile file;  // before tif: libtiff writes through it until it is closed (members go in
                         // reverse order, also when the constructor throws)
    TiffPtr tif;
    std::string path;
    int ny = 0;
    std::size_t rowBytes = 0;
    std::uint32_t rowsPerStrip = 1;
    std::vector<std::uint64_t> offsets;  // of each strip, reserved when opened

    Impl(const std::string& p, const RasterInfo& info, int nx, int nyIn, SampleType type, std::optional<double> noData)
        : out(p), path(p), ny(nyIn) {
        const double* gt = info.geoTransform;
        const bool defaultGt = gt[0] == 0.0 && gt[1] == 1.0 && gt[2] == 0.0 && gt[3] == 0.0 && gt[4] == 0.0 && gt[5] == 1.0;
        file.fd = ::open(out.tempPath().c_str(), O_RDWR | O_CLOEXEC);
        if (file.fd < 0) {
            const int err = errno;
            throw InputError(path + ": cannot write the GeoTIFF (" + std::strerror(err) + ")");
        }
        {
            TIFFOpenOptions* o = TIFFOpenOptionsAlloc();
            if (!o) throw InputError(path + ": cannot write the GeoTIFF (out of memory)");
            TIFFOpenOptionsSetErrorHandlerExtR(o, &onError, &msgs);
            TIFFOpenOptionsSetWarningHandlerExtR(o, &onWarning, &msgs);
            tif.reset(TIFFClientOpenExt(out.tempPath().c_str(),
                                        std::size_t(nx) * ny * 4 > (std::size_t(1) << 31) ? "w8" : "w",
                                        static_cast<thandle_t>(static_cast<void*>(&file)), &rfRead, &rfWrite, &rfSeek,
                                        &rfClose, &rfSize, &rfMap, &rfUnmap, o));
            TIFFOpenOptionsFree(o);
        }
        if (!tif) throw InputError(path + ": cannot write the GeoTIFF (" + msgs.firstError + ")");
        TIFF* t = tif.get();
        static const TIFFFieldInfo kFields[] = {
            {kTagModelPixelScale, -1, -1, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1, const_cast<char*>("ModelPixelScale")},
            {kTagModelTiepoint, -1, -1, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1, const_cast<char*>("ModelTiepoint")},
            {kTagModelTransformation, -1, -1, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1, const_cast<char*>("ModelTransformation")},
            {kTagGeoKeyDirectory, -1, -1, TIFF_SHORT, FIELD_CUSTOM, 1, 1, const_cast<char*>("GeoKeyDirectory")},
            {kTagGeoDoubleParams, -1, -1, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1, const_cast<char*>("GeoDoubleParams")},
            {kTagGeoAsciiParams, -1, -1, TIFF_ASCII, FIELD_CUSTOM, 1, 0, const_cast<char*>("GeoAsciiParams")},
            {kTagGdalNoData, -1, -1, TIFF_ASCII, FIELD_CUSTOM, 1, 0, const_cast<char*>("GDALNoDataValue")},
        };
        if (TIFFMergeFieldInfo(t, kFields, sizeof kFields / sizeof kFields[0]) != 0)
            throw InputError(path + ": cannot write the GeoTIFF (tag registration failed)");

        const std::uint16_t bps = type == SampleType::UInt8 ? 8 : type == SampleType::UInt16 ? 16 : 32;
        const std::uint16_t fmt = type == SampleType::Float32 ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT;
        rowBytes = std::size_t(nx) * (bps / 8);
        // Strips of about 64 KiB or more.
        rowsPerStrip = std::uint32_t(std::clamp<std::size_t>((65536 + rowBytes - 1) / rowBytes, 1, std::size_t(ny)));
        TIFFSetField(t, TIFFTAG_IMAGEWIDTH, std::uint32_t(nx));
        TIFFSetField(t, TIFFTAG_IMAGELENGTH, std::uint32_t(ny));
        TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
        TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, bps);
        TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, fmt);
        TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
        TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
        TIFFSetField(t, TIFFTAG_COMPRESSION, COMPRESSION_NONE);
        TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, rowsPerStrip);

        // The grid of `info` (cell corners, PixelIsArea), the CRS's GeoKeys as read.
        if (!defaultGt) {
            if (gt[2] == 0.0 && gt[4] == 0.0 && gt[5] < 0.0) {
                const double scale[3] = {gt[1], -gt[5], 0.0};
                const double tie[6] = {0.0, 0.0, 0.0, gt[0], gt[3], 0.0};
                TIFFSetField(t, kTagModelPixelScale, 3, scale);
                TIFFSetField(t, kTagModelTiepoint, 6, tie);
            } else {
                const double m[16] = {gt[1], gt[2], 0, gt[0], gt[4], gt[5], 0, gt[3], 0, 0, 0, 0, 0, 0, 0, 1};
                TIFFSetField(t, kTagModelTransformation, 16, m);
            }
        }
        std::vector<std::uint16_t> dir;
        if (info.geoTiffKeys) {
            dir = info.geoTiffKeys->directory;
            for (std::size_t k = 0; k < dir[3] && 4 + 4 * k + 3 < dir.size(); ++k)
                if (dir[4 + 4 * k] == 1025) {  // GTRasterTypeGeoKey: the geotransform is of corners
                    dir[4 + 4 * k + 1] = 0;
                    dir[4 + 4 * k + 3] = 1;
                }
        }  // no CRS: no GeoKeys at all (GDAL would read a key directory as an unknown local CRS)
        if (!dir.empty()) {
            TIFFSetField(t, kTagGeoKeyDirectory, int(dir.size()), dir.data());
            if (info.geoTiffKeys && !info.geoTiffKeys->doubleParams.empty())
                TIFFSetField(t, kTagGeoDoubleParams, int(info.geoTiffKeys->doubleParams.size()),
                             info.geoTiffKeys->doubleParams.data());
            if (info.geoTiffKeys && !info.geoTiffKeys->asciiParams.empty())
                TIFFSetField(t, kTagGeoAsciiParams, info.geoTiffKeys->asciiParams.c_str());
        }
        if (noData) {
            char buf[64];
            if (std::isnan(*noData)) std::snprintf(buf, sizeof buf, "nan");
            else std::snprintf(buf, sizeof buf, "%.17g", *noData);
            TIFFSetField(t, kTagGdalNoData, buf);
        }

        // Every strip's place, in row order (see ReservingFile): libtiff appends each at the end
        // of the file and records the offset; nothing is written. The data pointer is not read.
        const std::uint32_t strips = (std::uint32_t(ny) + rowsPerStrip - 1) / rowsPerStrip;
        offsets.resize(strips);
        unsigned char none = 0;
        file.reserving = true;
        for (std::uint32_t st = 0; st < strips; ++st) {
            const std::uint32_t rows = std::min<std::uint32_t>(rowsPerStrip, std::uint32_t(ny) - st * rowsPerStrip);
            const tmsize_t bytes = tmsize_t(std::size_t(rows) * rowBytes);
            const std::uint64_t before = file.size;
            if (TIFFWriteRawStrip(t, st, &none, bytes) != bytes) {
                file.reserving = false;
                throw InputError(path + ": cannot write the GeoTIFF (" + msgs.firstError + ")");
            }
            offsets[st] = file.size - std::uint64_t(bytes);
            if (offsets[st] < before) throw std::logic_error("geotiff: a strip was not appended at the end");
        }
        file.reserving = false;
    }
};

std::unique_ptr<StripWriter> StripWriter::open(const std::string& path, const RasterInfo& info, int nx, int ny,
                                               SampleType type, std::optional<double> noData) {
    if (!info.crsWkt.empty() && !info.geoTiffKeys) return nullptr;  // a CRS only GDAL can encode
    std::unique_ptr<StripWriter> w(new StripWriter);
    w->impl_ = std::make_unique<Impl>(path, info, nx, ny, type, noData);
    return w;
}

StripWriter::StripWriter() = default;
StripWriter::~StripWriter() = default;

int StripWriter::rowsPerStrip() const { return int(impl_->rowsPerStrip); }
int StripWriter::strips() const { return int((std::uint32_t(impl_->ny) + impl_->rowsPerStrip - 1) / impl_->rowsPerStrip); }

void StripWriter::writeStrip(int strip, const void* data) {
    Impl& m = *impl_;
    const std::uint32_t s = std::uint32_t(strip);
    const std::uint32_t r0 = s * m.rowsPerStrip, rows = std::min<std::uint32_t>(m.rowsPerStrip, std::uint32_t(m.ny) - r0);
    if (s >= m.offsets.size()) throw std::logic_error("geotiff: no strip " + std::to_string(strip));
    // Into the place reserved for it when the file was opened: strips may come in any order.
    if (!pwriteAll(m.file.fd, static_cast<const unsigned char*>(data), std::size_t(rows) * m.rowBytes, m.offsets[s])) {
        // errno says why (a full disk, a file size limit).
        const int err = errno;
        writeFailed(m.path, "write error at strip " + std::to_string(s) + ", rows " + std::to_string(r0) + " .. " +
                                std::to_string(r0 + rows - 1),
                    err);
    }
}

void StripWriter::finish() {
    Impl& m = *impl_;
    errno = 0;
    if (!TIFFWriteDirectory(m.tif.get()) || !m.msgs.firstError.empty()) writeFailed(m.path, m.msgs.firstError, errno);
    TIFF* raw = m.tif.release();
    errno = 0;
    TIFFClose(raw);
    if (!m.msgs.firstError.empty()) writeFailed(m.path, m.msgs.firstError, errno);
    m.out.commit();
}

bool writeGeoTiff(const std::string& path, const RasterInfo& info, int nx, int ny, SampleType type,
                  const void* data, std::optional<double> noData) {
    std::unique_ptr<StripWriter> w = StripWriter::open(path, info, nx, ny, type, noData);
    if (!w) return false;
    const unsigned char* bytes = static_cast<const unsigned char*>(data);
    const std::size_t rowBytes = std::size_t(nx) * (type == SampleType::UInt8 ? 1 : type == SampleType::UInt16 ? 2 : 4);
    for (int s = 0; s < w->strips(); ++s) w->writeStrip(s, bytes + std::size_t(s) * std::size_t(w->rowsPerStrip()) * rowBytes);
    w->finish();
    return true;
}

}  // namespace vantage::geotiff
