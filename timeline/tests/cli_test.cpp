// The dustdome command itself: validate's exit status and messages, and eval's JSON, which must
// be exactly the library's evaluation printed by scene::toJson.
#include "dustdome/scene/scene_json.h"
#include "dustdome/timeline/show.h"

#include <array>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <sys/wait.h>

namespace dustdome::timeline {
namespace {

struct CommandResult {
    int status;
    std::string out;
};

CommandResult run(const std::string& args) {
    const std::string cmd = std::string(DUSTDOME_EXE) + " " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    CommandResult r{-1, {}};
    if (!p) return r;
    std::array<char, 4096> buf;
    std::size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
    const int s = pclose(p);
    r.status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
    return r;
}

TEST(Cli, ValidateGoodAndBad) {
    const CommandResult good = run("validate shows/default.yaml");
    EXPECT_EQ(good.status, 0) << good.out;
    EXPECT_EQ(good.out.rfind("shows/default.yaml: ok", 0), 0u) << good.out;
    const CommandResult bad = run("validate timeline/tests/data/bad/albedo_range.yaml");
    EXPECT_EQ(bad.status, 1);
    EXPECT_EQ(bad.out,
              "timeline/tests/data/bad/albedo_range.yaml:6:13: error: 'nebula.optics.albedo' "
              "(1.5) must be in [0, 1]\n");
}

TEST(Cli, EvalPrintsTheLibrarysScene) {
    const Show show = Show::load("shows/keyframed_optics.yaml");
    for (std::int64_t frame : {show.firstFrame(), std::int64_t{45}, show.lastFrame()}) {
        const CommandResult r =
            run("eval shows/keyframed_optics.yaml --frame " + std::to_string(frame));
        EXPECT_EQ(r.status, 0) << r.out;
        EXPECT_EQ(r.out, scene::toJson(show.evaluateFrame(frame))) << frame;
    }
    // At the albedo key t = 3 s (frame 90) and on the step segment after it (frame 100).
    for (int frame : {90, 100}) {
        const CommandResult r =
            run("eval shows/keyframed_optics.yaml --frame " + std::to_string(frame));
        EXPECT_NE(r.out.find("\"albedo\": 0.29999999999999999,"), std::string::npos) << r.out;
    }
    const CommandResult t = run("eval shows/keyframed_optics.yaml --time 1.25");
    EXPECT_EQ(t.out, scene::toJson(show.evaluateTime(1.25)));
    EXPECT_NE(t.out.find("\"seconds\": 1.25\n"), std::string::npos) << t.out;
}

TEST(Cli, DocsCheckAcceptsTheCommittedReference) {
    const CommandResult r = run("docs show-format --check docs/show-format.md");
    EXPECT_EQ(r.status, 0) << r.out;
    const CommandResult p = run("docs show-format");
    EXPECT_NE(p.out.find("| `albedo` | number | yes | `0.6` | in [0, 1] |"), std::string::npos)
        << p.out;
}

TEST(Cli, EvalRefusesFramesOutsideTheShow) {
    const CommandResult r = run("eval shows/default.yaml --frame 100000000");
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.out.find("dustdome: error: frame 100000000 is outside the show"), std::string::npos)
        << r.out;
}

TEST(Cli, EvalRefusesATimeThatIsNotANumber) {
    // `eval --time nan` printed a scene at time NaN with exit status 0.
    for (const char* t : {"nan", "inf", "-inf"}) {
        const CommandResult r = run(std::string("eval shows/default.yaml --time ") + t);
        EXPECT_EQ(r.status, 1) << t;
        EXPECT_EQ(r.out, std::string("dustdome: error: --time must be a finite number of seconds "
                                     "(got ") +
                             (t[0] == '-' ? "-inf" : t) + ")\n")
            << t;
    }
}

TEST(Cli, ValidateRefusesFilesThatAreNotRegularFiles) {
    // A FIFO would block the reader for ever; /dev/zero would be read until memory ran out.
    const CommandResult z = run("validate /dev/zero");
    EXPECT_EQ(z.status, 1);
    EXPECT_EQ(z.out, "cannot read '/dev/zero': it is a character device, not a regular file\n");
}

}  // namespace
}  // namespace dustdome::timeline
