// Streaming raster I/O: see raster_stream.h.
#include "engine/io/raster_stream.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <unordered_map>

namespace vantage {

// ---- GeoTiffRowSource ---------------------------------------------------------------------

struct GeoTiffRowSource::Impl {
    std::unique_ptr<geotiff::BlockReader> reader;
    int bw = 1, bh = 1;
    // Decoded block rows: the blocks meeting a column range, as stored (block after block,
    // each blockBytes()), least recently used first out.
    struct Entry {
        int blockRow = -1, bx0 = 0, bx1 = 0;  // blocks bx0 .. bx1 - 1
        std::vector<unsigned char> samples;
        std::uint64_t used = 0;
    };
    std::vector<Entry> cache;
    std::size_t capacity = 4;
    std::uint64_t clock = 0;

    const Entry& get(int b, int bx0, int bx1) {
        ++clock;
        for (Entry& e : cache)
            if (e.blockRow == b && e.bx0 == bx0 && e.bx1 == bx1) {
                e.used = clock;
                return e;
            }
        Entry* slot = nullptr;
        if (cache.size() < capacity) {
            cache.emplace_back();
            slot = &cache.back();
        } else {
            slot = &*std::min_element(cache.begin(), cache.end(),
                                      [](const Entry& a, const Entry& c) { return a.used < c.used; });
        }
        const std::size_t bytes = reader->blockBytes();
        slot->blockRow = -1;
        slot->samples.resize(std::size_t(bx1 - bx0) * bytes);
        for (int bx = bx0; bx < bx1; ++bx)
            if (!reader->decodeBlock(b, bx, slot->samples.data() + std::size_t(bx - bx0) * bytes))
                throw StreamReadError(reader->header().info.path + ": cannot decode " +
                                      std::string(bw < reader->header().field.nx ? "tile row " : "strip ") +
                                      std::to_string(b) + " (truncated or corrupt file)");
        slot->blockRow = b;
        slot->bx0 = bx0;
        slot->bx1 = bx1;
        slot->used = clock;
        return *slot;
    }
};

GeoTiffRowSource::GeoTiffRowSource() = default;
GeoTiffRowSource::~GeoTiffRowSource() = default;

std::unique_ptr<GeoTiffRowSource> GeoTiffRowSource::open(const std::string& path) {
    std::unique_ptr<geotiff::BlockReader> r = geotiff::BlockReader::open(path);
    if (!r) return nullptr;
    std::unique_ptr<GeoTiffRowSource> s(new GeoTiffRowSource);
    s->impl_ = std::make_unique<Impl>();
    s->impl_->bw = r->blockWidth();
    s->impl_->bh = r->blockHeight();
    // Enough block rows for the two sides' windows and their overlaps: 4, or, for short strips,
    // some 64 rows a side more.
    const int bh = s->impl_->bh;
    s->impl_->capacity = 4 + (bh < 64 ? std::size_t(2 * ((64 + bh - 1) / bh)) : 0);
    s->impl_->reader = std::move(r);
    return s;
}

const Dem& GeoTiffRowSource::header() const { return impl_->reader->header(); }
int GeoTiffRowSource::width() const { return header().field.nx; }
int GeoTiffRowSource::height() const { return header().field.ny; }
double GeoTiffRowSource::cellX() const { return header().field.cellX; }
double GeoTiffRowSource::cellY() const { return header().field.cellY; }
int GeoTiffRowSource::blockRows() const { return impl_->bh; }

std::size_t GeoTiffRowSource::cacheBytes() const {
    std::size_t n = 0;
    for (const Impl::Entry& e : impl_->cache) n += e.samples.capacity();
    return n;
}

void GeoTiffRowSource::readRows(int row0, int rows, int col0, int cols, float* dst, std::size_t stride) {
    Impl& m = *impl_;
    const int bw = m.bw, bh = m.bh;
    const int bx0 = col0 / bw, bx1 = (col0 + cols - 1) / bw + 1;
    const std::size_t sb = std::size_t(m.reader->sampleBytes()), blockBytes = m.reader->blockBytes();
    for (int b = row0 / bh; b * bh < row0 + rows; ++b) {
        const Impl::Entry& e = m.get(b, bx0, bx1);
        const int r0 = std::max(row0, b * bh), r1 = std::min(row0 + rows, (b + 1) * bh);
        for (int r = r0; r < r1; ++r) {
            float* d = dst + std::size_t(r - row0) * stride;
            for (int bx = bx0; bx < bx1; ++bx) {
                const int x0 = std::max(col0, bx * bw), x1 = std::min(col0 + cols, (bx + 1) * bw);
                const unsigned char* block = e.samples.data() + std::size_t(bx - bx0) * blockBytes;
                m.reader->toHeights(block + (std::size_t(r - b * bh) * std::size_t(bw) + std::size_t(x0 - bx * bw)) * sb,
                                    std::size_t(x1 - x0), d + (x0 - col0));
            }
        }
    }
}

// ---- StreamedGeoTiffWriter ----------------------------------------------------------------

struct StreamedGeoTiffWriter::Impl {
    std::unique_ptr<geotiff::StripWriter> w;
    std::string path;
    int ny = 0, rps = 1, stripsLeft = 0;
    std::size_t rowBytes = 0;
    struct Pending {
        std::vector<unsigned char> bytes;
        int rows = 0;  // rows in so far
    };
    std::unordered_map<int, Pending> pending;  // strips with some rows in
    std::vector<std::vector<unsigned char>> spare;
};

StreamedGeoTiffWriter::StreamedGeoTiffWriter() = default;
StreamedGeoTiffWriter::~StreamedGeoTiffWriter() = default;

std::unique_ptr<StreamedGeoTiffWriter> StreamedGeoTiffWriter::open(const std::string& path, const RasterInfo& info,
                                                                   int nx, int ny, geotiff::SampleType type,
                                                                   std::optional<double> noData) {
    std::unique_ptr<geotiff::StripWriter> w = geotiff::StripWriter::open(path, info, nx, ny, type, noData);
    if (!w) return nullptr;
    std::unique_ptr<StreamedGeoTiffWriter> s(new StreamedGeoTiffWriter);
    s->impl_ = std::make_unique<Impl>();
    Impl& m = *s->impl_;
    m.path = path;
    m.ny = ny;
    m.rps = w->rowsPerStrip();
    m.stripsLeft = w->strips();
    m.rowBytes = std::size_t(nx) * (type == geotiff::SampleType::UInt8 ? 1 : type == geotiff::SampleType::UInt16 ? 2 : 4);
    m.w = std::move(w);
    return s;
}

void StreamedGeoTiffWriter::writeRow(int row, const void* data) {
    Impl& m = *impl_;
    const int s = row / m.rps;
    const int rowsInStrip = std::min(m.rps, m.ny - s * m.rps);
    auto [it, fresh] = m.pending.try_emplace(s);
    Impl::Pending& p = it->second;
    if (fresh) {
        if (!m.spare.empty()) {
            p.bytes = std::move(m.spare.back());
            m.spare.pop_back();
        }
        p.bytes.resize(std::size_t(rowsInStrip) * m.rowBytes);
    }
    std::memcpy(p.bytes.data() + std::size_t(row - s * m.rps) * m.rowBytes, data, m.rowBytes);
    if (++p.rows == rowsInStrip) {
        m.w->writeStrip(s, p.bytes.data());
        m.spare.push_back(std::move(p.bytes));
        m.pending.erase(it);
        --m.stripsLeft;
    }
}

void StreamedGeoTiffWriter::finish() {
    Impl& m = *impl_;
    if (m.stripsLeft != 0 || !m.pending.empty())
        throw InputError(m.path + ": cannot write the GeoTIFF (" + std::to_string(m.stripsLeft) + " strips incomplete)");
    m.w->finish();
    // A side file of an older raster of this name would override what was just written.
    std::error_code ec;
    std::filesystem::remove(m.path + ".aux.xml", ec);
}

}  // namespace vantage
