// dustdome_fuzz: a seeded mutation fuzzer for the targets of fuzz_targets.h (issue 18).
//
//   dustdome_fuzz --target show [--seconds 30] [--runs N] [--seed 1] [--max-input-seconds 1]
//                 [--max-size 4194304] [--out DIR] [SEED_FILES_OR_FOLDERS...]
//   dustdome_fuzz --target show --replay FILE...     run saved inputs once each
//   dustdome_fuzz --list
//
// Each run takes the seeds (the target's own valid files and those given), then applies one to
// eight random mutations per input: bit flips, interesting bytes, inserted, deleted, repeated or
// spliced ranges, dictionary words, integers at their boundaries written over 1, 2, 4 or 8
// bytes, numbers in text replaced by extreme ones, truncation. Inputs the target accepts join
// the corpus (up to 2000), a cheap stand-in for coverage feedback. The sequence of inputs
// depends only on --seed and the seeds, so a failure is reproducible; the failing input itself
// is saved to DIR (the working folder by default) as fuzz-<target>-<kind>.bin:
//   crash   a signal or a sanitizer report (the sanitizer's death callback saves the input);
//   error   an exception other than dustdome::Error escaped;
//   slow    an input took longer than --max-input-seconds (issue 18: every show under 10 MB and
//           every volume or FITS file is accepted or refused in under 1 s), in wall time or in
//           CPU time (this process's and its children's) where that is less, the load of other
//           processes not counted;
//   hang    an input ran past 10 x --max-input-seconds (+10 s) and was stopped by an alarm.
// Exit status: 0 when no input failed, 1 otherwise.
#include "fuzz_targets.h"

#include "dustdome/base/atomic_file.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <random>
#include <string>
#include <vector>

extern "C" __attribute__((weak)) void __sanitizer_set_death_callback(void (*)(void));

namespace dustdome::fuzz {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// CPU seconds used by this process (all threads) and by its children that have been waited
// for (getrusage: RUSAGE_SELF and RUSAGE_CHILDREN, user and system): a volume is read in a
// child process (base/contained.h), whose time is the input's too.
double processCpuSeconds() {
    auto seconds = [](int who) {
        rusage u{};
        getrusage(who, &u);
        return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
    };
    return seconds(RUSAGE_SELF) + seconds(RUSAGE_CHILDREN);
}

// The input being run, for the crash handlers (which may use only async-signal-safe calls).
const std::string* g_input = nullptr;
char g_crashPath[4096];
char g_hangPath[4096];
pid_t g_driver = 0;

void saveInput(const char* path) {
    if (!g_input || ::getpid() != g_driver) return;  // a contained child's crash is not ours
    const int fd = ::open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) return;
    const char* p = g_input->data();
    std::size_t n = g_input->size();
    while (n > 0) {
        const ssize_t w = ::write(fd, p, n);
        if (w <= 0) break;
        p += w;
        n -= std::size_t(w);
    }
    ::close(fd);
    const char note[] = "\ndustdome_fuzz: the input is saved as ";
    [[maybe_unused]] ssize_t r = ::write(2, note, sizeof note - 1);
    r = ::write(2, path, std::strlen(path));
    r = ::write(2, "\n", 1);
}

extern "C" void onDeath() {
    saveInput(g_crashPath);
}

extern "C" void onSignal(int sig) {
    saveInput(sig == SIGALRM ? g_hangPath : g_crashPath);
    if (sig == SIGALRM) ::_exit(3);
    std::signal(sig, SIG_DFL);
    std::raise(sig);
}

void installHandlers() {
    g_driver = ::getpid();
    if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(onDeath);
    for (const int s : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGALRM})
        std::signal(s, onSignal);
}

void armAlarm(double seconds) {
    itimerval t{};
    t.it_value.tv_sec = long(seconds);
    t.it_value.tv_usec = long((seconds - double(long(seconds))) * 1e6);
    ::setitimer(ITIMER_REAL, &t, nullptr);
}

class Mutator {
public:
    Mutator(std::uint64_t seed, const std::vector<std::string>* words, std::size_t maxSize)
        : m_rng(seed), m_words(words), m_maxSize(maxSize) {}

    std::string mutate(const std::vector<std::string>& corpus) {
        std::string s = corpus[below(corpus.size())];
        const int n = 1 + int(below(8));
        for (int i = 0; i < n; ++i) once(s, corpus);
        if (s.size() > m_maxSize) s.resize(m_maxSize);
        return s;
    }

private:
    std::size_t below(std::size_t n) { return n == 0 ? 0 : std::size_t(m_rng() % n); }
    std::size_t position(const std::string& s) { return below(s.size() + 1); }

    void once(std::string& s, const std::vector<std::string>& corpus) {
        static const std::uint64_t k_ints[] = {0,
                                               1,
                                               0x7f,
                                               0x80,
                                               0xff,
                                               0x7fff,
                                               0x8000,
                                               0xffff,
                                               0x7fffffff,
                                               0x80000000,
                                               0xffffffff,
                                               0x100000000,
                                               0x7fffffffffffffff,
                                               0x8000000000000000,
                                               0xffffffffffffffff};
        static const char* k_numbers[] = {"1e308",
                                          "-1e308",
                                          "5e-324",
                                          "1e999",
                                          "nan",
                                          "inf",
                                          "-1",
                                          "0",
                                          "2147483648",
                                          "4294967297",
                                          "9223372036854775808",
                                          "1e9",
                                          "65536",
                                          "-0"};
        switch (below(11)) {
            case 0:  // flip a bit
                if (!s.empty()) s[below(s.size())] ^= char(1 << below(8));
                break;
            case 1:  // an interesting byte
                if (!s.empty()) {
                    static const char k_bytes[] = {0, '\n', '\xff', '\x7f', '\x80', ' ', '"', '\\'};
                    s[below(s.size())] = k_bytes[below(sizeof k_bytes)];
                }
                break;
            case 2: {  // insert random bytes
                std::string r(1 + below(16), '\0');
                for (char& c : r) c = char(m_rng());
                s.insert(position(s), r);
                break;
            }
            case 3: {  // delete a range
                if (s.empty()) break;
                const std::size_t at = below(s.size());
                s.erase(at, 1 + below(std::min<std::size_t>(s.size() - at, 64)));
                break;
            }
            case 4: {  // repeat a range, up to a thousand times (long and deep inputs)
                if (s.empty()) break;
                const std::size_t at = below(s.size());
                const std::string part =
                    s.substr(at, 1 + below(std::min<std::size_t>(s.size() - at, 32)));
                const std::size_t times = 1 + below(below(8) == 0 ? 1000 : 8);
                std::string rep;
                for (std::size_t i = 0; i < times && rep.size() < m_maxSize; ++i) rep += part;
                s.insert(at, rep);
                break;
            }
            case 5: {  // splice a range of another input
                const std::string& other = corpus[below(corpus.size())];
                if (other.empty()) break;
                const std::size_t at = below(other.size());
                s.insert(
                    position(s),
                    other.substr(at, 1 + below(std::min<std::size_t>(other.size() - at, 256))));
                break;
            }
            case 6:  // a dictionary word
                if (m_words && !m_words->empty())
                    s.insert(position(s), (*m_words)[below(m_words->size())]);
                break;
            case 7: {  // an integer at a boundary, over 1, 2, 4 or 8 bytes (little-endian)
                const std::size_t width = std::size_t(1) << below(4);
                if (s.size() < width) break;
                const std::uint64_t v = k_ints[below(std::size(k_ints))];
                const std::size_t at = below(s.size() - width + 1);
                std::memcpy(s.data() + at, &v, width);
                break;
            }
            case 8: {  // a number in the text replaced by an extreme one
                std::vector<std::size_t> starts;
                for (std::size_t i = 0; i < s.size(); ++i)
                    if (s[i] >= '0' && s[i] <= '9' && (i == 0 || s[i - 1] < '0' || s[i - 1] > '9'))
                        starts.push_back(i);
                if (starts.empty()) break;
                const std::size_t a = starts[below(starts.size())];
                std::size_t b = a;
                while (b < s.size() && ((s[b] >= '0' && s[b] <= '9') || s[b] == '.')) ++b;
                s.replace(a, b - a, k_numbers[below(std::size(k_numbers))]);
                break;
            }
            case 9:  // truncate
                s.resize(below(s.size() + 1));
                break;
            default: {  // swap two bytes
                if (s.size() < 2) break;
                std::swap(s[below(s.size())], s[below(s.size())]);
                break;
            }
        }
    }

    std::mt19937_64 m_rng;
    const std::vector<std::string>* m_words;
    std::size_t m_maxSize;
};

void addSeeds(std::vector<std::string>& corpus, const fs::path& p) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
        std::vector<fs::path> files;
        for (const auto& e : fs::recursive_directory_iterator(p, ec))
            if (e.is_regular_file()) files.push_back(e.path());
        std::sort(files.begin(), files.end());  // the same corpus order on every machine
        for (const fs::path& f : files) corpus.push_back(readFile(f, std::uint64_t{128} << 20));
    } else {
        corpus.push_back(readFile(p, std::uint64_t{128} << 20));
    }
}

int usage() {
    std::fprintf(stderr,
                 "usage: dustdome_fuzz --target NAME [--seconds S] [--runs N] [--seed K]\n"
                 "       [--max-input-seconds T] [--max-size BYTES] [--out DIR] [SEEDS...]\n"
                 "       dustdome_fuzz --target NAME --replay FILE...\n"
                 "       dustdome_fuzz --list\n");
    return 2;
}

int run(int argc, char** argv) {
    std::string name;
    double seconds = 30, maxInputSeconds = 1;
    long long runs = -1;
    std::uint64_t seed = 1;
    std::size_t maxSize = std::size_t(4) << 20;
    fs::path out = ".";
    bool replay = false;
    std::vector<fs::path> paths;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
            return argv[++i];
        };
        if (a == "--list") {
            for (const Target& t : targets()) std::printf("%-11s %s\n", t.name, t.what);
            return 0;
        }
        if (a == "--target")
            name = value();
        else if (a == "--seconds")
            seconds = std::stod(value());
        else if (a == "--runs")
            runs = std::stoll(value());
        else if (a == "--seed")
            seed = std::stoull(value());
        else if (a == "--max-input-seconds")
            maxInputSeconds = std::stod(value());
        else if (a == "--max-size")
            maxSize = std::stoull(value());
        else if (a == "--out")
            out = value();
        else if (a == "--replay")
            replay = true;
        else if (!a.empty() && a[0] == '-')
            return usage();
        else
            paths.push_back(a);
    }
    const Target* target = nullptr;
    for (const Target& t : targets())
        if (name == t.name) target = &t;
    if (!target) return usage();
    fs::create_directories(out);
    std::snprintf(g_crashPath, sizeof g_crashPath, "%s/fuzz-%s-crash.bin", out.c_str(),
                  target->name);
    std::snprintf(g_hangPath, sizeof g_hangPath, "%s/fuzz-%s-hang.bin", out.c_str(), target->name);
    installHandlers();

    std::vector<std::string> corpus;
    if (!replay) corpus = target->builtinSeeds();
    for (const fs::path& p : paths) addSeeds(corpus, p);
    if (corpus.empty()) corpus.push_back({});
    const std::size_t seeds = corpus.size();

    Mutator mutator(seed, target->dictionary, maxSize);
    const double hangSeconds = 10.0 * maxInputSeconds + 10.0;
    long long done = 0, refused = 0, failures = 0;
    double slowest = 0;
    std::string input;
    g_input = &input;
    const auto start = Clock::now();
    auto failed = [&](const char* kind, const std::string& why) {
        const fs::path file = out / (std::string("fuzz-") + target->name + "-" + kind + ".bin");
        writeFileAtomically(file, input);
        std::fprintf(stderr, "dustdome_fuzz %s: input %lld (%zu bytes): %s; saved as %s\n",
                     target->name, done, input.size(), why.c_str(), file.c_str());
        ++failures;
    };
    for (;;) {
        if (replay) {
            if (std::size_t(done) >= corpus.size()) break;
            input = corpus[std::size_t(done)];
        } else {
            if (runs >= 0 ? done >= runs
                          : std::chrono::duration<double>(Clock::now() - start).count() >= seconds)
                break;
            // The seeds first, as they are; then mutations.
            input = std::size_t(done) < seeds ? corpus[std::size_t(done)] : mutator.mutate(corpus);
        }
        const auto t0 = Clock::now();
        const double cpu0 = processCpuSeconds();
        armAlarm(hangSeconds);
        int result = 0;
        try {
            result = target->run(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
        } catch (const std::exception& e) {
            failed("error", std::string("an exception other than dustdome::Error: ") + e.what());
        } catch (...) {
            failed("error", "an exception of unknown type");
        }
        armAlarm(0);
        // The input's own cost: its wall time, or its CPU time (this process's and its reading
        // child's) where that is less. On a shared machine (CI runs the suite two tests at a
        // time) the wall clock also counts the time other processes held the cores; a
        // multithreaded read (OpenVDB's TBB) has a CPU time above its wall time, and the wall
        // time is then what it took.
        const double t = std::min(std::chrono::duration<double>(Clock::now() - t0).count(),
                                  processCpuSeconds() - cpu0);
        if (t > maxInputSeconds) {
            char why[128];
            std::snprintf(why, sizeof why, "took %.3f s, more than %.3f s", t, maxInputSeconds);
            failed("slow", why);
        }
        slowest = std::max(slowest, t);
        refused += result;
        if (result == 0 && !replay && corpus.size() < 2000 && std::size_t(done) >= seeds)
            corpus.push_back(input);
        ++done;
    }
    g_input = nullptr;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    std::printf(
        "dustdome_fuzz %s: %lld inputs in %.1f s (%.0f/s), %lld refused with an error, "
        "%lld accepted, slowest %.3f s, corpus %zu (seed %llu)%s\n",
        target->name, done, elapsed, double(done) / std::max(elapsed, 1e-9), refused,
        done - refused, slowest, corpus.size(), static_cast<unsigned long long>(seed),
        failures ? "; FAILED" : "");
    return failures ? 1 : 0;
}

}  // namespace
}  // namespace dustdome::fuzz

int main(int argc, char** argv) {
    int status = 2;
    try {
        status = dustdome::fuzz::run(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "dustdome_fuzz: %s\n", e.what());
    }
    std::error_code ec;
    std::filesystem::remove_all(dustdome::fuzz::scratchFolder(), ec);
    return status;
}
