// dustdome generate (the nebula generator of paper 000 section 4.3) and dustdome bench volumes.
// Thin: the work is in core/volumes.
#include "commands.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"
#include "dustdome/timeline/schema.h"
#include "dustdome/volumes/generator.h"
#include "dustdome/volumes/illumination.h"
#include "dustdome/volumes/pyramid.h"
#include "dustdome/volumes/volume_io.h"

#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace dustdome::tools {
namespace {

using namespace dustdome::volumes;

glm::dvec3 vec3(const std::vector<double>& v) {
    return {v[0], v[1], v[2]};
}

MemoryBudget budgetFrom(double gib) {
    return gib > 0.0 ? MemoryBudget(static_cast<std::uint64_t>(gib * 1073741824.0))
                     : MemoryBudget::system();
}

// What `generate` was given: the recipe's name, and every option's value; only the options given
// override the recipe (as a show's keys override its `recipe`).
struct GenerateOptions {
    std::string recipe = "bubble";
    scene::DustGeneratorRecipe given;
    std::vector<double> center{0, 0, 0}, cloudDirection{0, 0, -1}, globuleCenter{0, 0, 0};
    std::vector<double> origin{-5, -5, -5}, size{10, 10, 10};
    double depthPerParsec = 1.0;
    double memoryBudgetGiB = 0.0;
    std::string out;
    // The recipe options added (addRecipeOptions) and how each copies its value into a recipe.
    std::vector<std::pair<CLI::Option*, std::function<void(scene::DustGeneratorRecipe&)>>> fields;
};

void generate(GenerateOptions& o) {
    scene::DustGeneratorRecipe recipe = scene::namedRecipe(o.recipe);
    for (const auto& [option, copy] : o.fields)
        if (option->count() > 0) copy(recipe);
    const Box box{vec3(o.origin), vec3(o.size)};
    const auto t0 = std::chrono::steady_clock::now();
    Volume v;
    v.dust = generateNebula(recipe, box, o.depthPerParsec, budgetFrom(o.memoryBudgetGiB));
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    writeVolume(o.out, v);
    const auto [lo, hi] = std::minmax_element(v.dust.values().begin(), v.dust.values().end());
    std::printf(
        "%s: recipe %s, density %s voxels of %.4g pc, tau_sct/pc %.4g .. %.4g (generated "
        "in %.2f s)\n",
        o.out.c_str(), o.recipe.c_str(), v.dust.dims().str().c_str(), v.dust.voxelLength(),
        static_cast<double>(*lo), static_cast<double>(*hi), seconds);
}

// The recipe's options: --name for the show key name (underscores as dashes), described by the
// show schema's declaration (timeline/src/schema.cpp), so the two cannot drift apart.
void addRecipeOptions(CLI::App& gen, GenerateOptions& o) {
    using R = scene::DustGeneratorRecipe;
    auto docOf = [](const std::string& key) {
        const timeline::ParamDecl* d = timeline::findParameter("nebula.dust.generator", key);
        DD_CHECK_MSG(d, "no show key nebula.dust.generator." + key);
        std::string doc(d->doc);
        if (!d->unit.empty()) doc += " (" + std::string(d->unit) + ")";
        return doc + "; default: the recipe's";
    };
    auto flag = [](std::string key) {
        std::replace(key.begin(), key.end(), '_', '-');
        return "--" + key;
    };
    auto number = [&](const std::string& key, double R::*field) {
        CLI::Option* opt = gen.add_option(flag(key), o.given.*field, docOf(key));
        o.fields.emplace_back(opt, [&o, field](R& r) { r.*field = o.given.*field; });
    };
    auto vector = [&](const std::string& key, std::vector<double>& value, glm::dvec3 R::*field) {
        CLI::Option* opt = gen.add_option(flag(key), value, docOf(key))->expected(3);
        o.fields.emplace_back(opt, [&value, field](R& r) { r.*field = vec3(value); });
    };
    {
        CLI::Option* opt = gen.add_option("--seed", o.given.seed, docOf("seed"));
        o.fields.emplace_back(opt, [&o](R& r) { r.seed = o.given.seed; });
    }
    vector("center", o.center, &R::center);
    number("bubble_radius", &R::bubbleRadius);
    number("bubble_density", &R::bubbleDensity);
    number("shell_thickness", &R::shellThickness);
    number("falloff_length", &R::falloffLength);
    vector("cloud_direction", o.cloudDirection, &R::cloudDirection);
    number("cloud_distance", &R::cloudDistance);
    number("cloud_edge_width", &R::cloudEdgeWidth);
    number("cloud_density", &R::cloudDensity);
    vector("globule_center", o.globuleCenter, &R::globuleCenter);
    number("globule_radius", &R::globuleRadius);
    number("globule_density", &R::globuleDensity);
    number("noise_amplitude", &R::noiseAmplitude);
    number("noise_frequency", &R::noiseFrequency);
    {
        CLI::Option* opt =
            gen.add_option("--noise-octaves", o.given.noiseOctaves, docOf("noise_octaves"));
        o.fields.emplace_back(opt, [&o](R& r) { r.noiseOctaves = o.given.noiseOctaves; });
    }
    number("noise_persistence", &R::noisePersistence);
    number("noise_ridge", &R::noiseRidge);
    number("noise_warp", &R::noiseWarp);
    number("edge_falloff", &R::edgeFalloff);
}

// Median wall-clock and process CPU seconds over `repeat` runs. CPU time shows how much of the
// two cores a run had when other processes share the machine.
struct Timing {
    double wall = 0.0, cpu = 0.0;
};

double cpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

template <typename F>
Timing median(int repeat, F&& f) {
    std::vector<double> wall, cpu;
    for (int r = 0; r < repeat; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = cpuSeconds();
        f();
        cpu.push_back(cpuSeconds() - c0);
        wall.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(wall.begin(), wall.end());
    std::sort(cpu.begin(), cpu.end());
    return {wall[wall.size() / 2], cpu[cpu.size() / 2]};
}

void report(const char* what, const Timing& t, double target) {
    std::printf("%-44s %7.3f s wall, %7.3f s cpu", what, t.wall, t.cpu);
    if (target > 0.0)
        std::printf("  (target <= %.1f s: %s)", target, t.wall <= target ? "met" : "MISSED");
    std::printf("\n");
    std::fflush(stdout);
}

scene::DustGeneratorRecipe benchRecipe(int n) {
    scene::DustGeneratorRecipe r;  // the `bubble` recipe: shell, cloud, warped ridged turbulence
    r.resolution = n;
    return r;
}
const Box k_benchBox{{-5, -5, -5}, {10, 10, 10}};
const glm::dvec3 k_benchStar{0.3, -0.2, 0.4};  // inside the bubble, off the voxel lattice
constexpr int k_benchLevels = 4;

// One scene as a render would prepare it: dust, a 4-level pyramid, one star's depths for every
// level. Run in a child process so that its peak resident memory can be measured alone.
std::uint64_t buildScene(int n) {
    const MemoryBudget budget = MemoryBudget::system();
    const DustPyramid pyramid(generateNebula(benchRecipe(n), k_benchBox, 1.0, budget),
                              k_benchLevels, budget);
    const StarIllumination light(pyramid, k_benchStar, budget);
    std::uint64_t bytes = 0;
    for (int i = 0; i < pyramid.levelCount(); ++i)
        bytes += pyramid.level(i).bytes() + light.level(i).bytes();
    return bytes;
}

// Peak RSS (KiB) of `dustdome bench volumes --scene-child n`, from wait4's rusage.
long childPeakKiB(int n) {
    const std::string nStr = std::to_string(n);
    std::string self = "/proc/self/exe";
    std::vector<std::string> args{"dustdome", "bench", "volumes", "--scene-child", nStr};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawn(&pid, self.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
        throw Error("bench volumes: cannot start the child process for the memory measurement");
    int status = 0;
    rusage ru{};
    if (wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
        throw Error("bench volumes: the " + nStr + "^3 scene child failed");
    return ru.ru_maxrss;
}

void benchVolumes(int repeat, int sceneChild) {
    if (sceneChild > 0) {
        const std::uint64_t bytes = buildScene(sceneChild);
        std::printf("  (child) scene %d^3: %s in grids\n", sceneChild, formatBytes(bytes).c_str());
        return;
    }
    const MemoryBudget budget = MemoryBudget::system();
    std::printf("dustdome bench volumes: medians of %d runs, %u hardware threads\n", repeat,
                std::thread::hardware_concurrency());
    // Memory first: posix_spawn's child starts in the parent's address space (vfork), and its
    // ru_maxrss would count whatever the parent holds by then.
    for (int n : {256, 512}) {
        const long kib = childPeakKiB(n);
        std::printf("scene %d^3 (dust, %d-level pyramid, 1 star): peak RSS %.1f MiB\n", n,
                    k_benchLevels, static_cast<double>(kib) / 1024.0);
        std::fflush(stdout);
    }
    for (int n : {128, 256}) {
        const DustGrid dust = generateNebula(benchRecipe(n), k_benchBox, 1.0, budget);
        const std::string label = "illumination " + std::to_string(n) + "^3, one star";
        report((label + ", level 0").c_str(),
               median(repeat, [&] { (void)computeStarDepth(dust, k_benchStar, budget); }),
               n == 128 ? 0.2 : 2.0);
        const DustPyramid pyramid(dust, k_benchLevels, budget);
        report((label + ", " + std::to_string(k_benchLevels) + " levels").c_str(),
               median(repeat, [&] { (void)StarIllumination(pyramid, k_benchStar, budget); }), 0.0);
    }
    // Issue 22: 128^3, the show files' default resolution, within 2 s on 2 cores for every recipe.
    for (const std::string& name : scene::recipeNames()) {
        scene::DustGeneratorRecipe r = scene::namedRecipe(name);
        r.resolution = 128;
        report(("generate 128^3, recipe " + name).c_str(),
               median(repeat, [&] { (void)generateNebula(r, k_benchBox, 1.0, budget); }), 2.0);
    }
    report("generate 256^3 (the bubble recipe)",
           median(repeat, [&] { (void)generateNebula(benchRecipe(256), k_benchBox, 1.0, budget); }),
           2.0);
    const DustGrid dust = generateNebula(benchRecipe(256), k_benchBox, 1.0, budget);
    report("pyramid 256^3, 4 levels",
           median(repeat, [&] { (void)DustPyramid(dust, k_benchLevels, budget); }), 0.0);
}

}  // namespace

void addVolumeCommands(CLI::App& app, CLI::App& bench, CommandContext&) {
    auto o = std::make_shared<GenerateOptions>();
    auto* gen = app.add_subcommand(
        "generate", "Generate a reflection nebula (paper 000 section 4.3) and write a volume file");
    gen->add_option("--out,-o", o->out,
                    "Output: FILE.vdb, or FILE.json / FILE.raw (raw float32 "
                    "+ JSON sidecar)")
        ->required();
    gen->add_option("--box-origin", o->origin, "Box min corner (pc)")
        ->expected(3)
        ->capture_default_str();
    gen->add_option("--box-size", o->size, "Box extent per axis (pc)")
        ->expected(3)
        ->capture_default_str();
    gen->add_option("--depth-per-pc", o->depthPerParsec,
                    "V-band scattering depth per parsec at the shell's peak (density 1)")
        ->capture_default_str();
    // Checked by the generator's own validation, with its did-you-mean (scene::namedRecipe).
    gen->add_option("--recipe", o->recipe,
                    "Named recipe (bubble, filaments, globule, cavity); the options below override "
                    "its values")
        ->capture_default_str();
    {
        CLI::Option* opt = gen->add_option("--resolution", o->given.resolution,
                                           "Voxels along the box's longest edge")
                               ->capture_default_str();
        o->fields.emplace_back(
            opt, [o](scene::DustGeneratorRecipe& r) { r.resolution = o->given.resolution; });
    }
    addRecipeOptions(*gen, *o);
    gen->add_option("--memory-budget", o->memoryBudgetGiB,
                    "Refuse volumes larger than this (GiB; default: half the physical memory)");
    // The recipe's ranges are the show files' (timeline/src/schema.cpp), so that `generate`
    // accepts what a show's generator accepts (issue 20: `--noise-octaves 0` was taken here and
    // refused in a show).
    for (CLI::Option* opt : gen->get_options()) {
        std::string key = opt->get_name(false, true);
        if (key.rfind("--", 0) != 0) continue;
        key = key.substr(2);
        std::replace(key.begin(), key.end(), '-', '_');
        const timeline::ParamDecl* decl = timeline::findParameter("nebula.dust.generator", key);
        if (!decl || decl->range.describe().empty()) continue;
        const timeline::Range range = decl->range;
        opt->check(CLI::Validator(
            [range](std::string& text) -> std::string {
                double v = 0;
                try {
                    std::size_t used = 0;
                    v = std::stod(text, &used);
                    if (used != text.size()) return "'" + text + "' is not a number";
                } catch (const std::exception&) {
                    return "'" + text + "' is not a number";
                }
                return range.contains(v) ? std::string() : text + " is not " + range.describe();
            },
            range.describe()));
    }
    gen->callback([o] { generate(*o); });

    auto repeat = std::make_shared<int>(5);
    auto sceneChild = std::make_shared<int>(0);
    auto* b = bench.add_subcommand(
        "volumes",
        "Illumination 128^3 / 256^3, generation 256^3, peak memory of 256^3 / 512^3 scenes");
    b->add_option("--repeat", *repeat, "Runs per timing (the median is reported)")
        ->capture_default_str();
    b->add_option("--scene-child", *sceneChild)->group("");  // internal: the measured child
    b->callback([repeat, sceneChild] { benchVolumes(std::max(1, *repeat), *sceneChild); });
}

}  // namespace dustdome::tools
