// OpenVDB's file structure read by dustdome's own code (vdb_header.h has the layout and why).
#include "dustdome/volumes/vdb_header.h"

#include "dustdome/base/error.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstring>

namespace dustdome::volumes {
namespace {

static_assert(std::endian::native == std::endian::little,
              "OpenVDB files are read as little-endian; add byte swapping for this platform");

constexpr std::int64_t k_magic = 0x56444220;  // OPENVDB_MAGIC (openvdb/version.h)
constexpr std::uint32_t k_versionNodeMaskCompression = 222;
constexpr std::uint32_t k_versionSelectiveCompression = 220;
constexpr std::size_t k_uuidBytes = 36;     // 32 hex digits and 4 hyphens
constexpr char k_uniqueSeparator = '\x1e';  // GridDescriptor::addSuffix's record separator

// Bytes at an offset, from memory or from a file (pread: nothing is read that is not needed).
class Source {
public:
    virtual ~Source() = default;
    virtual std::uint64_t size() const = 0;
    virtual bool read(std::uint64_t at, void* out, std::size_t n) const = 0;
};

class MemorySource final : public Source {
public:
    explicit MemorySource(std::string_view b) : m_b(b) {}
    std::uint64_t size() const override { return m_b.size(); }
    bool read(std::uint64_t at, void* out, std::size_t n) const override {
        if (at > m_b.size() || n > m_b.size() - at) return false;
        std::memcpy(out, m_b.data() + at, n);
        return true;
    }

private:
    std::string_view m_b;
};

class FileSource final : public Source {
public:
    FileSource(int fd, std::uint64_t size) : m_fd(fd), m_size(size) {}
    std::uint64_t size() const override { return m_size; }
    bool read(std::uint64_t at, void* out, std::size_t n) const override {
        if (at > m_size || n > m_size - at) return false;
        char* p = static_cast<char*>(out);
        while (n > 0) {
            const ssize_t r = ::pread(m_fd, p, n, static_cast<off_t>(at));
            if (r < 0 && errno == EINTR) continue;
            if (r <= 0) return false;
            p += r;
            at += static_cast<std::uint64_t>(r);
            n -= static_cast<std::size_t>(r);
        }
        return true;
    }

private:
    int m_fd;
    std::uint64_t m_size;
};

class Cursor {
public:
    Cursor(const Source& s, const std::string& file) : m_s(s), m_file(file) {}

    [[noreturn]] void fail(const std::string& what) const { throw Error(m_file + ": " + what); }
    [[noreturn]] void truncated(const std::string& what) const {
        fail("truncated or corrupt: " + what + " at byte " + std::to_string(m_pos) +
             " runs past the end of the file (" + std::to_string(m_s.size()) + " bytes)");
    }

    std::uint64_t pos() const { return m_pos; }
    std::uint64_t remaining() const { return m_s.size() - m_pos; }
    void seek(std::uint64_t p) { m_pos = p; }

    template <class T>
    T get(const char* what) {
        T v{};
        if (!m_s.read(m_pos, &v, sizeof v)) truncated(what);
        m_pos += sizeof v;
        return v;
    }
    void skip(std::uint64_t n, const std::string& what) {
        if (n > remaining()) truncated(what);
        m_pos += n;
    }
    std::string string(const std::string& what) {
        const auto n = get<std::uint32_t>(what.c_str());
        if (n > remaining()) truncated(what + " of " + std::to_string(n) + " bytes");
        std::string s(n, '\0');
        if (n > 0 && !m_s.read(m_pos, s.data(), n)) truncated(what);
        m_pos += n;
        return s;
    }

private:
    const Source& m_s;
    const std::string& m_file;
    std::uint64_t m_pos = 0;
};

// A MetaMap (MetaMap::readMeta): returns the entries of interest, skips the rest unread.
void readMetaMap(Cursor& c, const std::string& where, VdbGridHeader* grid) {
    const auto count = c.get<std::uint32_t>("the metadata count");
    // Each entry takes at least its three 4-byte lengths.
    if (count > c.remaining() / 12)
        c.fail("corrupt: " + where + " claims " + std::to_string(count) +
               " metadata entries, more than its bytes can hold");
    for (std::uint32_t i = 0; i < count; ++i) {
        const std::string name = c.string("a metadata name in " + where);
        const std::string type = c.string("the type of metadata '" + name + "' in " + where);
        const auto size = c.get<std::uint32_t>("a metadata size");
        const bool vec3i = type == "vec3i" && size == 12;
        if (grid && vec3i &&
            (name == "dustdome_dims" || name == "file_bbox_min" || name == "file_bbox_max")) {
            std::array<std::int64_t, 3> v{};
            for (std::int64_t& x : v) x = c.get<std::int32_t>("a vec3i");
            (name == "dustdome_dims"   ? grid->dustdomeDims
             : name == "file_bbox_min" ? grid->bboxMin
                                       : grid->bboxMax) = v;
        } else {
            c.skip(size,
                   "metadata '" + name + "' of " + std::to_string(size) + " bytes in " + where);
        }
    }
}

VdbFileHeader parse(const Source& s, const std::string& file) {
    Cursor c(s, file);
    VdbFileHeader h;
    std::int64_t magic = 0;
    if (!s.read(0, &magic, sizeof magic) || magic != k_magic)
        c.fail("not a readable OpenVDB file (it does not begin with OpenVDB's magic number)");
    c.seek(sizeof magic);
    h.fileVersion = c.get<std::uint32_t>("the file version");
    if (h.fileVersion < k_minVdbFileVersion || h.fileVersion > k_maxVdbFileVersion)
        c.fail("not a readable OpenVDB file (file format version " + std::to_string(h.fileVersion) +
               "; dustdome reads versions " + std::to_string(k_minVdbFileVersion) + " to " +
               std::to_string(k_maxVdbFileVersion) + ")");
    c.skip(8, "the library version");
    h.hasGridOffsets = c.get<std::uint8_t>("the grid offsets flag") != 0;
    if (h.fileVersion >= k_versionSelectiveCompression &&
        h.fileVersion < k_versionNodeMaskCompression)
        c.skip(1, "the compression flag");
    c.skip(k_uuidBytes, "the UUID");
    readMetaMap(c, "the file's metadata", nullptr);
    if (!h.hasGridOffsets) return h;  // a stream: no offsets to check (vdb_io.cpp reads it)

    const auto count = c.get<std::int32_t>("the grid count");
    // A descriptor takes at least three lengths and three offsets.
    if (count < 0 || std::uint64_t(count) > c.remaining() / 36)
        c.fail("corrupt: the file claims " + std::to_string(count) +
               " grids, more than its bytes can hold");
    for (std::int32_t i = 0; i < count; ++i) {
        VdbGridHeader g;
        std::string unique = c.string("a grid name");
        g.name = unique.substr(0, unique.find(k_uniqueSeparator));
        const std::string where = "grid '" + printable(g.name) + "'";
        g.type = c.string("the type of " + where);
        c.string("the instance parent of " + where);
        g.gridOffset = c.get<std::int64_t>("the offsets of a grid");
        g.blockOffset = c.get<std::int64_t>("the offsets of a grid");
        g.endOffset = c.get<std::int64_t>("the offsets of a grid");
        const auto here = static_cast<std::int64_t>(c.pos());
        if (g.gridOffset < here || g.blockOffset < g.gridOffset || g.endOffset < g.blockOffset)
            c.fail("corrupt: " + where + " has its data at bytes " + std::to_string(g.gridOffset) +
                   ", " + std::to_string(g.blockOffset) + " and " + std::to_string(g.endOffset) +
                   ", not in order after its descriptor (byte " + std::to_string(here) + ")");
        if (std::uint64_t(g.endOffset) > s.size())
            c.fail("truncated: " + where + " ends at byte " + std::to_string(g.endOffset) +
                   ", but the file has " + std::to_string(s.size()) + " bytes");
        // The grid's own metadata, which must end before its voxel data.
        c.seek(std::uint64_t(g.gridOffset));
        if (h.fileVersion >= k_versionNodeMaskCompression) c.skip(4, "the compression of " + where);
        readMetaMap(c, "the metadata of " + where, &g);
        if (c.pos() > std::uint64_t(g.blockOffset))
            c.fail("corrupt: the metadata of " + where + " runs into its voxel data (byte " +
                   std::to_string(g.blockOffset) + ")");
        c.seek(std::uint64_t(g.endOffset));
        h.grids.push_back(std::move(g));
    }
    return h;
}

}  // namespace

VdbFileHeader parseVdbHeader(std::string_view bytes, const std::string& file) {
    return parse(MemorySource(bytes), file);
}

VdbFileHeader readVdbHeader(const std::filesystem::path& file) {
    const std::string name = file.string();
    // O_NONBLOCK: a FIFO is refused below instead of waited on.
    const int fd = ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        if (errno == ENOENT) throw Error(name + ": no such file");
        throw Error(name + ": cannot be opened: " + std::strerror(errno));
    }
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) throw Error(name + ": not a regular file");
    return parse(FileSource(fd, static_cast<std::uint64_t>(st.st_size)), name);
}

}  // namespace dustdome::volumes
