#include "dustdome/farm/slurm.h"

#include "dustdome/base/error.h"
#include "dustdome/base/version.h"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>

extern char** environ;

namespace dustdome::farm {

namespace fs = std::filesystem;

namespace {
void requireAbsolute(const fs::path& p, const char* what) {
    if (p.empty() || !p.is_absolute())
        throw Error(std::string(what) + " '" + p.string() + "' must be an absolute path");
    if (p.string().find('\n') != std::string::npos)
        throw Error(std::string(what) + " '" + p.string() + "' contains a newline");
}

// #SBATCH lines end at whitespace, and Slurm expands %A, %a, %x, ... in file names ("%%" is a
// literal percent sign; sbatch(1) "filename pattern").
std::string sbatchFileName(const fs::path& p) {
    std::string out;
    for (char c : p.string()) {
        if (c == '%')
            out += "%%";
        else
            out += c;
    }
    return out;
}

// Job names: letters, digits and . _ - (others become _).
std::string jobName(const std::string& show) {
    std::string out = "dustdome-";
    for (char c : show)
        out += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')
                   ? c
                   : '_';
    return out;
}
}  // namespace

std::string shellQuote(std::string_view s) {
    std::string out = "'";
    for (char c : s) {
        if (c == '\'')
            out += "'\\''";
        else
            out += c;
    }
    return out + "'";
}

void FarmJob::validate() const {
    requireAbsolute(dustdome, "the dustdome executable");
    requireAbsolute(show, "the show file");
    requireAbsolute(outputDir, "the output folder");
    requireAbsolute(cacheDir, "the cache folder");
    requireAbsolute(logDir, "the log folder");
    for (const char c : logDir.string())
        if (std::isspace(static_cast<unsigned char>(c)))
            throw Error("the log folder '" + logDir.string() +
                        "' contains whitespace, which an #SBATCH --output line cannot carry; "
                        "choose an output folder without spaces");
    if (frames.empty()) throw Error("no frames to render");
    if (framesPerChunk < 1)
        throw Error("--chunk must be at least 1 frame (got " + std::to_string(framesPerChunk) +
                    ")");
    if (request.cpus < 1)
        throw Error("--cpus must be at least 1 (got " + std::to_string(request.cpus) + ")");
    if (request.gpus < 0)
        throw Error("--gpus must be 0 or more (got " + std::to_string(request.gpus) + ")");
    if (request.throttle < 0)
        throw Error("--throttle must be 0 (no limit) or more (got " +
                    std::to_string(request.throttle) + ")");
    for (const std::string* s : {&request.partition, &request.time})
        for (const char c : *s)
            if (std::isspace(static_cast<unsigned char>(c)) || c == '\'' || c == '"')
                throw Error("'" + *s + "' is not a valid Slurm value (whitespace or quotes)");
}

fs::path batchScriptPath(const FarmJob& job) {
    return job.outputDir / "farm" / (job.showName + ".sbatch");
}

std::string slurmBatchScript(const FarmJob& job) {
    job.validate();
    const std::vector<FrameSet> chunks = job.chunks();
    const bool arithmetic = job.frames.runs().size() == 1;
    std::string s;
    s += "#!/bin/bash\n";
    s += "# dustdome farm: show '" + job.showName + "', frames " + job.frames.str() + ", " +
         std::to_string(chunks.size()) + " task(s) of at most " +
         std::to_string(job.framesPerChunk) + " frame(s).\n";
    s += "# Written by dustdome " + std::string(versionString()) +
         " (`dustdome farm submit`); submit it with sbatch. See docs/farm.md.\n";
    if (!job.note.empty()) {
        std::size_t start = 0;
        while (start < job.note.size()) {
            const std::size_t nl = std::min(job.note.find('\n', start), job.note.size());
            s += "# " + job.note.substr(start, nl - start) + "\n";
            start = nl + 1;
        }
    }
    s += "#SBATCH --job-name=" + jobName(job.showName) + "\n";
    s += "#SBATCH --array=0-" + std::to_string(chunks.size() - 1);
    if (job.request.throttle > 0) s += "%" + std::to_string(job.request.throttle);
    s += "\n";
    s += "#SBATCH --ntasks=1\n";
    s += "#SBATCH --cpus-per-task=" + std::to_string(job.request.cpus) + "\n";
    if (job.request.memoryMiB > 0)
        s += "#SBATCH --mem=" + std::to_string(job.request.memoryMiB) + "M\n";
    if (job.request.gpus > 0) s += "#SBATCH --gres=gpu:" + std::to_string(job.request.gpus) + "\n";
    if (!job.request.time.empty()) s += "#SBATCH --time=" + job.request.time + "\n";
    if (!job.request.partition.empty()) s += "#SBATCH --partition=" + job.request.partition + "\n";
    s += "#SBATCH --output=" + sbatchFileName(job.logDir) + "/%x-%A_%a.log" + "\n";
    // A task killed by a node failure runs again; --resume keeps the frames it had finished.
    s += "#SBATCH --requeue\n";
    s += "set -euo pipefail\n\n";
    s += "dustdome=" + shellQuote(job.dustdome.string()) + "\n";
    s += "show=" + shellQuote(job.show.string()) + "\n";
    s += "out=" + shellQuote(job.outputDir.string()) + "\n";
    s += "# One cache for all tasks (scattering tables; safe under concurrent creation).\n";
    s += "export DUSTDOME_CACHE_DIR=" + shellQuote(job.cacheDir.string()) + "\n";
    s += "# Mesa's llvmpipe renders on as many threads as the CPUs Slurm gave this task.\n";
    s += "export LP_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\"\n";
    s += "task=\"${SLURM_ARRAY_TASK_ID:?not a Slurm array task}\"\n\n";
    if (arithmetic) {
        const FrameRun r = job.frames.runs().front();
        s += "# Task i renders frames first + i*chunk .. min(that + chunk - 1, last).\n";
        s += "first=" + std::to_string(r.first) + " last=" + std::to_string(r.last) +
             " chunk=" + std::to_string(job.framesPerChunk) + "\n";
        s += "a=$((first + task * chunk))\n";
        s += "b=$((a + chunk - 1))\n";
        s += "if ((b > last)); then b=$last; fi\n";
        s += "if ((a > last)); then echo \"task $task: no frames (last is $last)\" >&2; exit 1; "
             "fi\n";
        s += "frames=\"$a-$b\"\n";
    } else {
        s += "# Task i renders chunks[i], a --frames list of at most chunk frames.\n";
        s += "chunks=(\n";
        for (const FrameSet& c : chunks) s += "  " + c.str() + "\n";
        s += ")\n";
        s += "if ((task >= ${#chunks[@]})); then echo \"task $task: no such chunk\" >&2; exit 1; "
             "fi\n";
        s += "frames=${chunks[task]}\n";
    }
    s += "\necho \"dustdome farm: task $task on $(hostname): frames $frames\"\n";
    s += "exec \"$dustdome\" render \"$show\" --frames \"$frames\" --resume --out \"$out\"";
    for (const std::string& o : job.renderOptions) s += " " + shellQuote(o);
    s += "\n";
    return s;
}

std::string parseSbatchJobId(std::string_view out) {
    auto isDigits = [](std::string_view v) {
        return !v.empty() && v.find_first_not_of("0123456789") == std::string_view::npos;
    };
    std::string_view text = out;
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back())))
        text.remove_suffix(1);
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front())))
        text.remove_prefix(1);
    // --parsable: "<id>" or "<id>;<cluster>" (the last line).
    std::string_view last =
        text.substr(text.rfind('\n') == std::string_view::npos ? 0 : text.rfind('\n') + 1);
    if (const std::string_view id = last.substr(0, last.find(';')); isDigits(id))
        return std::string(id);
    constexpr std::string_view k_submitted = "Submitted batch job ";
    if (const std::size_t p = text.find(k_submitted); p != std::string_view::npos) {
        std::string_view rest = text.substr(p + k_submitted.size());
        rest = rest.substr(0, rest.find_first_not_of("0123456789"));
        if (isDigits(rest)) return std::string(rest);
    }
    throw Error("sbatch printed no job id: '" + std::string(text) + "'");
}

ProcessResult runProcess(const std::vector<std::string>& argv) {
    if (argv.empty()) throw Error("runProcess: no program");
    int outPipe[2], errPipe[2];
    if (::pipe2(outPipe, O_CLOEXEC) != 0 || ::pipe2(errPipe, O_CLOEXEC) != 0)
        throw Error(std::string("cannot create a pipe: ") + std::strerror(errno));
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, outPipe[1], 1);
    posix_spawn_file_actions_adddup2(&actions, errPipe[1], 2);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawnp(&pid, argv[0].c_str(), &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(outPipe[1]);
    ::close(errPipe[1]);
    if (rc != 0) {
        ::close(outPipe[0]);
        ::close(errPipe[0]);
        throw Error("cannot run '" + argv[0] + "': " + std::strerror(rc));
    }
    ProcessResult result;
    pollfd fds[2] = {{outPipe[0], POLLIN, 0}, {errPipe[0], POLLIN, 0}};
    std::string* sinks[2] = {&result.out, &result.err};
    int open = 2;
    char buf[4096];
    while (open > 0) {
        if (::poll(fds, 2, -1) < 0) {
            if (errno == EINTR) continue;
            break;
        }
        for (int i = 0; i < 2; ++i) {
            if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
            const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
            if (n > 0) {
                sinks[i]->append(buf, std::size_t(n));
            } else if (n == 0 || errno != EINTR) {
                ::close(fds[i].fd);
                fds[i].fd = -1;
                --open;
            }
        }
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return result;
}

std::string submitBatchScript(const fs::path& script, const std::string& sbatch) {
    const ProcessResult r = runProcess({sbatch, "--parsable", script.string()});
    if (r.exitCode == 127 && r.out.empty()) throw Error("cannot run '" + sbatch + "': " + r.err);
    if (r.exitCode != 0) {
        std::string why = r.err.empty() ? r.out : r.err;
        while (!why.empty() && why.back() == '\n') why.pop_back();
        throw Error("sbatch failed (exit " + std::to_string(r.exitCode) + ") for '" +
                    script.string() + "': " + why);
    }
    return parseSbatchJobId(r.out);
}

}  // namespace dustdome::farm
