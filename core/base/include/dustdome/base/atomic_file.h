#pragma once
// Output that never appears half-written under its final name: write to a temporary file in the
// same directory, then rename(2), which POSIX makes atomic within one file system. A killed
// process leaves at most a temporary "<name>.tmp-<pid>-<n>" behind, never a truncated frame.
#include <filesystem>
#include <string_view>

namespace dustdome {

class AtomicFile {
public:
    explicit AtomicFile(std::filesystem::path finalPath);
    ~AtomicFile();  // removes the temporary file unless commit() succeeded
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    // Where to write. The directory of the final path is created if missing.
    const std::filesystem::path& tempPath() const { return m_temp; }
    const std::filesystem::path& finalPath() const { return m_final; }

    // fsyncs the temporary file and renames it onto the final path. Throws dustdome::Error.
    void commit();

private:
    std::filesystem::path m_final;
    std::filesystem::path m_temp;
    bool m_committed = false;
};

// Writes bytes to path atomically. Throws dustdome::Error naming the path on failure.
void writeFileAtomically(const std::filesystem::path& path, std::string_view bytes);

// Reads a whole file. Throws dustdome::Error naming the path on failure.
std::string readFile(const std::filesystem::path& path);

}  // namespace dustdome
