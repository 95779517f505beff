#include "dustdome/base/atomic_file.h"

#include "dustdome/base/error.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace dustdome {
namespace fs = std::filesystem;

namespace {
std::atomic<unsigned> g_counter{0};

std::string errnoText() { return std::strerror(errno); }
}  // namespace

AtomicFile::AtomicFile(fs::path finalPath) : m_final(std::move(finalPath)) {
    const fs::path dir = m_final.parent_path();
    if (!dir.empty()) {
        std::error_code ec;
        fs::create_directories(dir, ec);
        if (ec) throw Error("cannot create directory '" + dir.string() + "': " + ec.message());
    }
    m_temp = m_final;
    m_temp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(g_counter++);
}

AtomicFile::~AtomicFile() {
    if (!m_committed) {
        std::error_code ec;
        fs::remove(m_temp, ec);
    }
}

void AtomicFile::commit() {
    // fsync before rename: otherwise a crash after the rename can expose an empty file.
    const int fd = ::open(m_temp.c_str(), O_RDONLY);
    if (fd < 0) throw Error("cannot open '" + m_temp.string() + "' to commit it: " + errnoText());
    ::fsync(fd);
    ::close(fd);
    if (std::rename(m_temp.c_str(), m_final.c_str()) != 0)
        throw Error("cannot rename '" + m_temp.string() + "' to '" + m_final.string() +
                    "': " + errnoText());
    m_committed = true;
}

void writeFileAtomically(const fs::path& path, std::string_view bytes) {
    AtomicFile file(path);
    {
        std::ofstream out(file.tempPath(), std::ios::binary);
        if (!out) throw Error("cannot write '" + file.tempPath().string() + "': " + errnoText());
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        out.flush();
        if (!out) throw Error("write to '" + file.tempPath().string() + "' failed: " + errnoText());
    }
    file.commit();
}

std::string readFile(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error("cannot read '" + path.string() + "': " + errnoText());
    std::ostringstream s;
    s << in.rdbuf();
    if (in.bad()) throw Error("error reading '" + path.string() + "'");
    return std::move(s).str();
}

}  // namespace dustdome
