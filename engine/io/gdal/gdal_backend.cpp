// The GDAL module of engine/io/raster_io (see engine/io/gdal_backend.h): reading any raster GDAL
// reads, writing GeoTIFF / ESRI ASCII grid / PNG with GDAL's drivers, and WKT of a file's CRS.
// Built as libvantage_gdal.so, loaded on demand; the rest of the engine never links GDAL.
#include "engine/io/gdal_backend.h"

#include "engine/error.h"
#include "engine/io/raster_util.h"

#include <gdal.h>
#include <cpl_conv.h>
#include <cpl_error.h>
#include <cpl_string.h>
#include <ogr_srs_api.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <string>
#include <vector>

#include <cstdlib>
#include <unistd.h>

namespace vantage {

namespace fs = std::filesystem;
using raster_util::checkGeoTransform;
using raster_util::fmtDouble;

namespace {

void gdalInit() {
    static std::once_flag once;
    std::call_once(once, [] { GDALAllRegister(); });
}

// Collects GDAL's failure messages on this thread for the lifetime of the object (GDAL's
// handler stack is thread-local), so nothing is printed and messages go into InputErrors.
class GdalErrorCapture {
public:
    GdalErrorCapture() {
        CPLErrorReset();
        CPLPushErrorHandlerEx(&GdalErrorCapture::handler, this);
    }
    ~GdalErrorCapture() { CPLPopErrorHandler(); }
    GdalErrorCapture(const GdalErrorCapture&) = delete;
    GdalErrorCapture& operator=(const GdalErrorCapture&) = delete;

    bool failed() const { return failures_ > 0; }
    void reset() {
        failures_ = 0;
        message_.clear();
    }
    // " (GDAL: <first failure message>)" or "".
    std::string suffix() const { return message_.empty() ? std::string() : " (GDAL: " + message_ + ")"; }

private:
    static void CPL_STDCALL handler(CPLErr cls, CPLErrorNum, const char* msg) {
        auto* self = static_cast<GdalErrorCapture*>(CPLGetErrorHandlerUserData());
        if (!self || (cls != CE_Failure && cls != CE_Fatal)) return;
        ++self->failures_;
        if (self->message_.empty() && msg) self->message_ = msg;
    }
    int failures_ = 0;
    std::string message_;
};

struct DatasetCloser {
    void operator()(void* ds) const {
        if (ds) GDALClose(static_cast<GDALDatasetH>(ds));
    }
};
using DatasetPtr = std::unique_ptr<void, DatasetCloser>;

// GDAL reports errors met on its decoding worker threads (NUM_THREADS) through the process-wide
// handler, not the calling thread's capture: silence it once, when the first multi-threaded
// read asks. This module owns the process's GDAL state; nothing else in vantage uses GDAL.
void quietWorkerThreads() {
    static std::once_flag once;
    std::call_once(once, [] { CPLSetErrorHandler(CPLQuietErrorHandler); });
}

GDALDataType gdalTypeOf(gdal_backend::BandType t) {
    switch (t) {
    case gdal_backend::BandType::Byte: return GDT_Byte;
    case gdal_backend::BandType::UInt16: return GDT_UInt16;
    case gdal_backend::BandType::UInt32: return GDT_UInt32;
    case gdal_backend::BandType::Float32: return GDT_Float32;
    }
    return GDT_Byte;
}

// The GDAL drivers a DEM is read with. GDAL sniffs a file's content, not its name, so with every
// driver registered a damaged .asc can be taken for a grid-shift file (CTable2), whose open
// allocates a scanline of whatever width the header declares before anything can check it (found
// by the fuzz_gdal_raster target: 1.4 GB from a 146-byte file). The list holds the raster formats
// elevation, bathymetry and image data come in, geoid height grids (GTX, BYN, NGSGEOID)
// included; it leaves out datum grid-shift files (CTable2, NTv2, LOSLAS),
// satellite product and radar formats, network services (WMS, WCS, HTTP, ...), MEM (whose file
// names are raw memory pointers), DERIVED, and HDF4 (Debian's libdfalt keeps 660 KB it never
// frees from the first HDF4 open: the fuzz target's leak check stops on it; HDF4 DEMs are rare,
// HDF5's are read). VANTAGE_GDAL_DRIVERS=NAME,NAME,... replaces the
// list, VANTAGE_GDAL_DRIVERS=ALL allows every driver GDAL has.
const std::vector<std::string>& defaultDemDrivers() {
    static const std::vector<std::string> kDrivers = {
        "GTiff", "COG", "VRT", "HFA", "AIG", "AAIGrid", "GRASSASCIIGrid", "ISG", "SDTS", "DTED", "PNG",
        "JPEG", "GIF", "BMP", "PCIDSK", "PCRaster", "ILWIS", "SRTMHGT", "Leveller", "Terragen", "netCDF",
        "ISIS3", "ISIS2", "PDS", "PDS4", "VICAR", "ERS", "JP2OpenJPEG", "FIT", "RMF", "RST", "GSAG", "GSBG",
        "GS7BG", "WEBP", "MRF", "PNM", "MFF", "MFF2", "BT", "LAN", "LCP", "ACE2", "SNODAS", "KRO", "RRASTER",
        "ARG", "USGSDEM", "GXF", "BAG", "NWT_GRD", "SAGA", "XYZ", "HF2", "ZMap", "SIGDEM", "GPKG", "ENVI",
        "EHdr", "Zarr", "GTX", "BYN", "NGSGEOID", "HDF5", "HDF5Image", "GRIB", "NITF"};
    return kDrivers;
}

// The allowed drivers as GDAL wants them (a null-terminated array of names), or an empty list for
// every driver. `names` keeps the strings alive.
std::vector<const char*> allowedDrivers(std::vector<std::string>& names) {
    names.clear();
    const char* env = std::getenv("VANTAGE_GDAL_DRIVERS");
    if (env && std::string(env) == "ALL") return {};
    if (env && *env) {
        std::string s(env);
        std::size_t start = 0;
        while (start <= s.size()) {
            std::size_t comma = s.find(',', start);
            if (comma == std::string::npos) comma = s.size();
            std::string name = s.substr(start, comma - start);
            if (!name.empty()) {
                if (!GDALGetDriverByName(name.c_str()))
                    throw InputError("VANTAGE_GDAL_DRIVERS: '" + name +
                                     "' is not a GDAL driver here (expected names as `gdalinfo --formats` "
                                     "lists them, comma-separated, or ALL)");
                names.push_back(name);
            }
            start = comma + 1;
        }
        if (names.empty())
            throw InputError("VANTAGE_GDAL_DRIVERS: no driver names (expected NAME,NAME,... or ALL)");
    } else {
        names = defaultDemDrivers();
    }
    std::vector<const char*> list;
    for (const std::string& n : names) list.push_back(n.c_str());
    list.push_back(nullptr);
    return list;
}

// Opens `path` read-only as a raster with the allowed drivers. When none of them takes it, the
// error says which driver of GDAL's would have (identification reads only the header), so a user
// with an unusual format knows what to allow.
DatasetPtr openDemDataset(const std::string& path, const char* const* openOptions, GdalErrorCapture& cap,
                          const char* what) {
    std::vector<std::string> names;
    const std::vector<const char*> allowed = allowedDrivers(names);
    DatasetPtr ds(GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR,
                             allowed.empty() ? nullptr : allowed.data(), openOptions, nullptr));
    if (ds) return ds;
    std::string message = path + ": " + what + cap.suffix();
    if (!allowed.empty()) {
        if (GDALDriverH other = GDALIdentifyDriverEx(path.c_str(), GDAL_OF_RASTER, nullptr, nullptr)) {
            const std::string name = GDALGetDriverShortName(other);
            if (std::find(names.begin(), names.end(), name) == names.end())
                message += "; GDAL would read it as '" + name +
                           "', which is not a DEM format vantage reads (set VANTAGE_GDAL_DRIVERS=" + name +
                           " or ALL to allow it)";
        }
    }
    throw InputError(message);
}

std::string crsWktOf(const std::string& path) {
    gdalInit();
    GdalErrorCapture cap;
    DatasetPtr ds = openDemDataset(path, nullptr, cap, "GDAL cannot read the CRS");
    const char* wkt = GDALGetProjectionRef(static_cast<GDALDatasetH>(ds.get()));
    return wkt ? std::string(wkt) : std::string();
}

// A fresh directory next to the destination, removed with everything in it unless committed.
class TempDir {
public:
    explicit TempDir(const std::string& dest) : dest_(dest) {
        if (dest.empty()) throw InputError("output file name is empty");
        fs::path d(dest);
        if (!d.has_filename() || d.filename() == "." || d.filename() == "..")
            throw InputError(dest + ": not a file name");
        std::error_code ec;
        if (fs::is_directory(d, ec)) throw InputError(dest + ": is a directory");
        parent_ = d.parent_path().empty() ? fs::path(".") : d.parent_path();
        name_ = d.filename().string();
        std::string pattern = (parent_ / ("." + name_ + ".tmp-XXXXXX")).string();
        std::vector<char> buf(pattern.begin(), pattern.end());
        buf.push_back('\0');
        if (!::mkdtemp(buf.data())) {
            int err = errno;
            throw InputError(dest + ": cannot create output file in directory '" + parent_.string() +
                             "': " + std::strerror(err));
        }
        dir_ = buf.data();
    }
    ~TempDir() {
        if (!dir_.empty()) {
            std::error_code ec;
            fs::remove_all(dir_, ec);
        }
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    std::string file() const { return (dir_ / name_).string(); }

    // Moves the side files, then the raster, into the destination directory. `staleSideFiles`:
    // names (in the destination directory) of side files an older raster of this name may have;
    // those the new raster does not have are removed.
    void commit(const std::vector<std::string>& staleSideFiles) {
        std::error_code ec;
        if (!fs::is_regular_file(dir_ / name_, ec)) throw InputError(dest_ + ": GDAL wrote no file");
        std::vector<std::string> produced;
        for (const auto& entry : fs::directory_iterator(dir_, ec)) {
            const std::string n = entry.path().filename().string();
            if (n != name_) produced.push_back(n);
        }
        if (ec) throw InputError(dest_ + ": cannot list the temporary directory: " + ec.message());
        for (const std::string& n : produced) {
            if (std::rename((dir_ / n).c_str(), (parent_ / n).c_str()) != 0) {
                int err = errno;
                throw InputError(dest_ + ": cannot write the side file '" + (parent_ / n).string() +
                                 "': " + std::strerror(err));
            }
        }
        for (const std::string& s : staleSideFiles) {
            if (std::find(produced.begin(), produced.end(), s) != produced.end()) continue;
            fs::remove(parent_ / s, ec);
        }
        if (std::rename((dir_ / name_).c_str(), dest_.c_str()) != 0) {
            int err = errno;
            throw InputError(dest_ + ": cannot replace the file: " + std::strerror(err));
        }
        fs::remove_all(dir_, ec);
        dir_.clear();
    }

private:
    std::string dest_;
    fs::path parent_, dir_;
    std::string name_;
};

Dem readDemGdal(const std::string& path, int decodeThreads) {
    gdalInit();
    if (decodeThreads != 1) quietWorkerThreads();
    GdalErrorCapture cap;
    // NUM_THREADS: drivers that support it (GTiff) decode compressed blocks in parallel. An open
    // option of this dataset only (not a global configuration option); other drivers ignore it.
    std::string threadsOption = decodeThreads == 0 ? std::string("NUM_THREADS=ALL_CPUS")
                                                   : "NUM_THREADS=" + std::to_string(std::max(1, decodeThreads));
    const char* const openOptions[] = {threadsOption.c_str(), nullptr};
    DatasetPtr ds = openDemDataset(path, decodeThreads == 1 ? nullptr : openOptions, cap, "not a raster GDAL can read");
    GDALDatasetH h = static_cast<GDALDatasetH>(ds.get());

    Dem dem;
    RasterInfo& info = dem.info;
    info.path = path;
    if (GDALDriverH drv = GDALGetDatasetDriver(h)) info.driver = GDALGetDriverShortName(drv);

    const int nx = GDALGetRasterXSize(h), ny = GDALGetRasterYSize(h);
    if (GDALGetRasterCount(h) < 1) throw InputError(path + ": the raster has no bands");
    if (nx <= 0 || ny <= 0)
        throw InputError(path + ": empty raster (" + std::to_string(nx) + " x " + std::to_string(ny) + " cells)");
    if (std::size_t(nx) * std::size_t(ny) > kMaxRasterCells)
        throw InputError(path + ": " + std::to_string(nx) + " x " + std::to_string(ny) + " cells is more than " +
                         std::to_string(kMaxRasterCells) + ", the largest raster supported");

    if (GDALGetGeoTransform(h, info.geoTransform) != CE_None) {
        // No georeferencing: GDAL's default (pixel coordinates, row 0 at Y = 0 growing downwards).
        const double def[6] = {0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
        std::copy(def, def + 6, info.geoTransform);
        cap.reset();
        CPLErrorReset();
    }
    checkGeoTransform(path, info.geoTransform);
    const double* gt = info.geoTransform;

    double unitX = 1.0, unitY = 1.0;  // metres per geotransform unit along X and Y
    OGRSpatialReferenceH srs = GDALGetSpatialRef(h);
    if (srs && !OSRIsLocal(srs)) {
        if (const char* wkt = GDALGetProjectionRef(h)) info.crsWkt = wkt;
        info.geographic = OSRIsGeographic(srs) != 0;
        if (info.geographic) {
            OGRErr e1 = OGRERR_NONE, e2 = OGRERR_NONE;
            double a = OSRGetSemiMajor(srs, &e1);
            double invF = OSRGetInvFlattening(srs, &e2);
            if (e1 != OGRERR_NONE || !(a > 0.0)) a = 6378137.0;
            if (e2 != OGRERR_NONE || !(invF >= 0.0)) invF = 298.257223563;
            double radPerUnit = OSRGetAngularUnits(srs, nullptr);
            if (!(radPerUnit > 0.0)) radPerUnit = std::numbers::pi / 180.0;
            const double degPerUnit = radPerUnit * 180.0 / std::numbers::pi;
            const double latCentre = (gt[3] + 0.5 * nx * gt[4] + 0.5 * ny * gt[5]) * degPerUnit;
            if (!(latCentre >= -90.0 && latCentre <= 90.0))
                throw InputError(path + ": geographic raster whose centre latitude " + fmtDouble(latCentre) +
                                 " is not in -90 .. 90");
            unitX = degPerUnit * metresPerDegreeLongitude(latCentre, a, invF);
            unitY = degPerUnit * metresPerDegreeLatitude(latCentre, a, invF);
        } else {
            double m = OSRGetLinearUnits(srs, nullptr);
            if (m > 0.0 && std::isfinite(m)) unitX = unitY = m;
        }
    } else if (srs) {
        if (const char* wkt = GDALGetProjectionRef(h)) info.crsWkt = wkt;
        double m = OSRGetLinearUnits(srs, nullptr);
        if (m > 0.0 && std::isfinite(m)) unitX = unitY = m;
    }
    // Ground length of one step along columns (gt1, gt4) and along rows (gt2, gt5).
    dem.field.cellX = std::hypot(gt[1] * unitX, gt[4] * unitY);
    dem.field.cellY = std::hypot(gt[2] * unitX, gt[5] * unitY);
    if (!(dem.field.cellX > 0.0) || !(dem.field.cellY > 0.0) || !std::isfinite(dem.field.cellX) ||
        !std::isfinite(dem.field.cellY))
        throw InputError(path + ": cell size " + fmtDouble(dem.field.cellX) + " x " + fmtDouble(dem.field.cellY) +
                         " m is not usable");

    GDALRasterBandH band = GDALGetRasterBand(h, 1);
    int hasNoData = 0;
    const double noData = GDALGetRasterNoDataValue(band, &hasNoData);
    info.hasNoData = hasNoData != 0;
    info.noData = info.hasNoData ? noData : 0.0;
    int hasScale = 0, hasOffset = 0;
    double scale = GDALGetRasterScale(band, &hasScale);
    double offset = GDALGetRasterOffset(band, &hasOffset);
    if (!hasScale || !std::isfinite(scale)) scale = 1.0;
    if (!hasOffset || !std::isfinite(offset)) offset = 0.0;
    const double vertical = raster_util::verticalUnitToMetres(GDALGetRasterUnitType(band) ? GDALGetRasterUnitType(band) : "");

    Heightfield& f = dem.field;
    f.nx = nx;
    f.ny = ny;
    // Before the whole raster is allocated: the file(s) must be able to hold it. A damaged or
    // hostile header can declare far more cells than it has (an ASCII grid's nrows), and the
    // allocation would come first; reading the last row first to prove it is no cure (GDAL's
    // ASCII grid driver then walks every missing row back, one error each).
    // More than 4096 bytes of float32 cells per byte of file is beyond DEFLATE's (1032:1) and
    // LZW's (4096:1) largest expansion: refused, naming both sizes.
    {
        std::uint64_t fileBytes = 0;
        if (char** files = GDALGetFileList(h)) {
            for (char** p = files; *p; ++p) {
                std::error_code ec;
                const auto sz = std::filesystem::file_size(*p, ec);
                if (!ec) fileBytes += sz;
            }
            CSLDestroy(files);
        }
        const std::uint64_t cellBytes = std::uint64_t(nx) * std::uint64_t(ny) * sizeof(float);
        if (fileBytes > 0 && cellBytes / 4096 > fileBytes)
            throw InputError(path + ": declares " + std::to_string(nx) + " x " + std::to_string(ny) + " cells (" +
                             std::to_string(cellBytes >> 20) + " MiB as float32) in " + std::to_string(fileBytes) +
                             " bytes of file: more than any codec's 4096:1 expansion (truncated or corrupt header?)");
    }
    try {
        f.z.resize(f.count());
    } catch (const std::bad_alloc&) {
        throw InputError(path + ": out of memory for " + std::to_string(f.count()) + " cells");
    }
    cap.reset();
    CPLErr err = GDALRasterIO(band, GF_Read, 0, 0, nx, ny, f.z.data(), nx, ny, GDT_Float32, 0, 0);
    if (err != CE_None || cap.failed())
        throw InputError(path + ": cannot read the cells (truncated or corrupt file?)" + cap.suffix());

    const float nd = info.hasNoData ? float(noData) : 0.0f;
    const bool ndIsNan = info.hasNoData && std::isnan(noData);
    const bool transform = scale != 1.0 || offset != 0.0 || vertical != 1.0;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (float& v : f.z) {
        if ((info.hasNoData && !ndIsNan && v == nd) || !std::isfinite(v)) {
            v = nan;
        } else if (transform) {
            v = float((offset + scale * double(v)) * vertical);
        }
    }
    return dem;
}

void writeWithGdal(const std::string& path, RasterFormat fmt, const RasterInfo& info, int nx, int ny,
                   const gdal_backend::Band& band) {
    const GDALDataType type = gdalTypeOf(band.type);
    gdalInit();
    GdalErrorCapture cap;
    GDALDriverH mem = GDALGetDriverByName("MEM");
    if (!mem) throw InputError(path + ": GDAL's MEM driver is not available");
    const char* driverName = fmt == RasterFormat::GeoTiff ? "GTiff" : fmt == RasterFormat::AsciiGrid ? "AAIGrid" : "PNG";
    GDALDriverH drv = GDALGetDriverByName(driverName);
    if (!drv) throw InputError(path + ": GDAL's " + std::string(driverName) + " driver is not available");

    DatasetPtr src(GDALCreate(mem, "", nx, ny, 0, type, nullptr));
    if (!src) throw InputError(path + ": cannot create an in-memory raster" + cap.suffix());
    GDALDatasetH s = static_cast<GDALDatasetH>(src.get());
    char ptrOption[64];
    std::snprintf(ptrOption, sizeof ptrOption, "DATAPOINTER=%p", band.data);
    char* addOpts[] = {ptrOption, nullptr};
    if (GDALAddBand(s, type, addOpts) != CE_None)
        throw InputError(path + ": cannot create an in-memory raster" + cap.suffix());
    double gt[6];
    std::copy(info.geoTransform, info.geoTransform + 6, gt);
    GDALSetGeoTransform(s, gt);
    const std::string wkt = info.crsWkt.empty() && info.geoTiffKeys ? crsWktOf(info.path) : info.crsWkt;
    if (!wkt.empty() && GDALSetProjection(s, wkt.c_str()) != CE_None)
        throw InputError(path + ": the CRS cannot be written" + cap.suffix());
    GDALRasterBandH b = GDALGetRasterBand(s, 1);
    if (band.noData) GDALSetRasterNoDataValue(b, *band.noData);
    if (band.scale) GDALSetRasterScale(b, *band.scale);
    if (band.offset) GDALSetRasterOffset(b, *band.offset);

    if (fmt == RasterFormat::AsciiGrid && (info.geoTransform[2] != 0.0 || info.geoTransform[4] != 0.0))
        throw InputError(path + ": an ESRI ASCII grid cannot store a rotated geotransform; write a .tif instead");

    CPLStringList opts;
    std::vector<std::string> stale;
    const fs::path dest(path);
    const std::string name = dest.filename().string(), stem = dest.stem().string();
    switch (fmt) {
    case RasterFormat::GeoTiff:
        opts.SetNameValue("BIGTIFF", "IF_SAFER");
        stale = {name + ".aux.xml"};
        break;
    case RasterFormat::AsciiGrid:
        if (type == GDT_Float32) opts.SetNameValue("SIGNIFICANT_DIGITS", "9");  // float32 round trip
        stale = {name + ".aux.xml", stem + ".prj"};
        break;
    case RasterFormat::Png:
        opts.SetNameValue("WORLDFILE", "YES");
        stale = {name + ".aux.xml", stem + ".wld"};
        break;
    }
    if (cap.failed()) throw InputError(path + ": cannot prepare the raster" + cap.suffix());

    TempDir tmp(path);
    {
        DatasetPtr out(GDALCreateCopy(drv, tmp.file().c_str(), s, FALSE, opts.List(), nullptr, nullptr));
        if (!out || cap.failed()) throw InputError(path + ": cannot write the raster" + cap.suffix());
    }  // GDALClose flushes; its failures reach the capture
    if (cap.failed()) throw InputError(path + ": cannot write the raster" + cap.suffix());
    tmp.commit(stale);
}

}  // namespace

}  // namespace vantage

namespace {

using namespace vantage;

template <class F>
std::string guarded(F&& f) {
    try {
        f();
        return {};
    } catch (const std::exception& e) {
        return e.what()[0] ? std::string(e.what()) : std::string("GDAL failed");
    }
}

std::string apiReadDem(const std::string& path, int decodeThreads, Dem& out) {
    return guarded([&] { out = readDemGdal(path, decodeThreads); });
}
std::string apiWrite(const std::string& path, RasterFormat format, const RasterInfo& info, int nx, int ny,
                     const gdal_backend::Band& band) {
    return guarded([&] { writeWithGdal(path, format, info, nx, ny, band); });
}
std::string apiCrsWkt(const std::string& path, std::string& wkt) {
    return guarded([&] { wkt = crsWktOf(path); });
}

const gdal_backend::Api kApi{gdal_backend::kApiVersion, &apiReadDem, &apiWrite, &apiCrsWkt};

}  // namespace

extern "C" __attribute__((visibility("default"))) const vantage::gdal_backend::Api* vantage_gdal_backend_v1() {
    return &kApi;
}
