#include "dustdome/sequence/movie.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <optional>
#include <system_error>

extern char** environ;

namespace dustdome::sequence {
namespace fs = std::filesystem;

fs::path findFfmpeg() {
    if (const char* forced = std::getenv("DUSTDOME_FFMPEG"); forced && *forced) {
        const fs::path p(forced);
        return ::access(p.c_str(), X_OK) == 0 ? p : fs::path();
    }
    const char* path = std::getenv("PATH");
    if (!path) return {};
    const std::string dirs(path);
    std::size_t start = 0;
    while (start <= dirs.size()) {
        std::size_t colon = dirs.find(':', start);
        if (colon == std::string::npos) colon = dirs.size();
        const std::string dir = dirs.substr(start, colon - start);
        if (!dir.empty()) {
            const fs::path candidate = fs::path(dir) / "ffmpeg";
            if (::access(candidate.c_str(), X_OK) == 0) return candidate;
        }
        start = colon + 1;
    }
    return {};
}

namespace {

// The last `bytes` of a file (ffmpeg's log), for an error message.
std::string tailOf(const fs::path& file, std::size_t bytes) {
    std::string text;
    try {
        text = readFile(file);
    } catch (const Error&) {
        return {};
    }
    if (text.size() > bytes) text = "..." + text.substr(text.size() - bytes);
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    return text;
}

// Runs argv[0] (a path) with argv, stdout and stderr into `log`, without a shell; its exit status.
int run(const std::vector<std::string>& args, const fs::path& log) {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) throw Error("cannot run " + args[0] + ": " + std::strerror(rc));
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) throw Error("waiting for " + args[0] + ": " + std::strerror(errno));
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// A folder that is removed with everything in it when the object goes.
struct ScratchFolder {
    fs::path path;
    ~ScratchFolder() {
        std::error_code ec;
        if (!path.empty()) fs::remove_all(path, ec);
    }
};

}  // namespace

void encodeMovie(const MovieOptions& o) {
    if (o.frames.empty()) throw Error("no frames to make the movie " + o.out.string() + " from");
    if (!(o.fps > 0)) throw Error("the movie's frame rate must be positive (got " + std::to_string(o.fps) + ")");
    // Every frame first: a movie is made only of a complete sequence.
    for (const fs::path& f : o.frames) {
        std::error_code ec;
        if (!fs::is_regular_file(f, ec))
            throw Error("cannot make the movie " + o.out.string() + ": the frame " + f.string() +
                        " does not exist");
    }
    const fs::path ffmpeg = findFfmpeg();
    if (ffmpeg.empty())
        throw Error("cannot make the movie " + o.out.string() +
                    ": ffmpeg was not found on PATH (install Debian's ffmpeg package, as "
                    "scripts/setup does, or set DUSTDOME_FFMPEG to its path)");

    AtomicFile file(o.out);  // creates the folder; the temporary sits beside the movie
    ScratchFolder links{fs::path(file.tempPath().string() + ".frames")};
    fs::create_directories(links.path);
    for (std::size_t i = 0; i < o.frames.size(); ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "%08zu.png", i);
        fs::create_symlink(fs::absolute(o.frames[i]), links.path / name);
    }
    char fps[32];
    std::snprintf(fps, sizeof fps, "%.9g", o.fps);
    const fs::path log = links.path / "ffmpeg.log";
    const std::vector<std::string> args{
        ffmpeg.string(), "-nostdin", "-hide_banner", "-loglevel", "error", "-y",
        "-framerate", fps, "-i", (links.path / "%08d.png").string(),
        // yuv420p needs even edges; a domemaster normally has them.
        "-vf", "scale=trunc(iw/2)*2:trunc(ih/2)*2", "-c:v", "libx264", "-preset", "medium",
        "-crf", std::to_string(o.crf), "-pix_fmt", "yuv420p", "-r", fps, "-movflags", "+faststart",
        "-f", "mp4", file.tempPath().string()};
    const int rc = run(args, log);
    if (rc != 0)
        throw Error("ffmpeg failed (exit " + std::to_string(rc) + ") making the movie " +
                    o.out.string() + ": " + tailOf(log, 600));
    file.commit();
}

std::vector<fs::path> previewFramesIn(const fs::path& folder) {
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) throw Error("no folder " + folder.string());
    struct Entry {
        std::optional<long long> number;
        std::string name;
        fs::path path;
    };
    std::vector<Entry> entries;
    for (const auto& e : fs::directory_iterator(folder)) {
        const std::string name = e.path().filename().string();
        if (!e.is_regular_file() || e.path().extension() != ".png" || name.ends_with(".contact.png"))
            continue;
        Entry entry{std::nullopt, name, e.path()};
        const std::string stem = e.path().stem().string();
        const std::size_t end = stem.find_last_of("0123456789");
        if (end != std::string::npos) {
            std::size_t begin = end;
            while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
            if (end + 1 - begin <= 18) entry.number = std::stoll(stem.substr(begin, end + 1 - begin));
        }
        entries.push_back(std::move(entry));
    }
    if (entries.empty()) throw Error("no PNG frames in " + folder.string() + " (render with --png)");
    std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
        if (a.number != b.number) return a.number < b.number;
        return a.name < b.name;
    });
    std::vector<fs::path> out;
    for (Entry& e : entries) out.push_back(std::move(e.path));
    return out;
}

}  // namespace dustdome::sequence
