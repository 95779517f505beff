#include "dustdome/scene/generator_recipe.h"

#include "dustdome/base/error.h"
#include "dustdome/base/suggest.h"

#include <array>
#include <vector>

namespace dustdome::scene {
namespace {

// The named recipes (docs/volumes.md, "Recipes", shows each one's still). Lengths are fractions of
// the box's half-extent, as in DustGeneratorRecipe.
DustGeneratorRecipe filaments() {
    // A filamentary cloud (the Merope nebula, IC 2118): a small bubble, a broad cloud whose density
    // is carried by ridged, strongly warped turbulence, so that it breaks into sheets seen edge-on
    // as filaments, wisps between them, and dark lanes.
    DustGeneratorRecipe r;
    r.bubbleRadius = 0.12;  // the star's wind has cleared a little space around it
    r.bubbleDensity = 0.05;
    r.shellThickness = 0.15;
    r.falloffLength = 0.9;
    r.cloudDistance = 0.55;
    r.cloudEdgeWidth = 0.3;
    r.cloudDensity = 1.0;
    r.noiseAmplitude = 2.0;
    r.noiseFrequency = 2.0;
    r.noiseOctaves = 6;
    r.noisePersistence = 0.6;
    r.noiseRidge = 1.0;
    r.noiseWarp = 0.8;
    r.edgeFalloff = 0.2;  // the cloud fills its box: a wider fade keeps its faces dark
    return r;
}

DustGeneratorRecipe globule() {
    // A dark globule in front of a bright star (NGC 1999's dark cloud, the Bok globules of
    // IC 2944): the bubble recipe with a dense globule on the +z side of the star, between the
    // star and a camera on +z, seen dark against the lit shell with a bright forward-scattering
    // rim.
    DustGeneratorRecipe r;
    r.bubbleRadius = 0.3;
    r.bubbleDensity = 0.04;
    r.shellThickness = 0.1;
    r.falloffLength = 0.35;
    r.cloudDistance = 0.5;
    r.cloudEdgeWidth = 0.15;
    r.cloudDensity = 2.5;
    r.globuleCenter = {0.04, -0.02, 0.3};
    r.globuleRadius = 0.15;
    r.globuleDensity = 10.0;
    r.noiseAmplitude = 1.3;
    r.noiseFrequency = 3.0;
    r.noiseRidge = 0.3;
    r.noiseWarp = 0.6;
    return r;
}

DustGeneratorRecipe cavity() {
    // A cavity the camera can fly into (M78's bowl, the cavities of the Orion B cloud): a large
    // bubble whose centre sits toward +z, so that its wall opens through the soft +z face of
    // the box; dust walls with turbulent filaments around it and a dense cloud behind.
    DustGeneratorRecipe r;
    r.center = {0.0, 0.0, 0.3};
    r.bubbleRadius = 0.55;
    r.bubbleDensity = 0.01;
    r.shellThickness = 0.15;
    r.falloffLength = 0.4;
    r.cloudDistance = 0.55;
    r.cloudEdgeWidth = 0.2;
    r.cloudDensity = 2.0;
    r.noiseAmplitude = 1.5;
    r.noiseFrequency = 2.5;
    r.noiseOctaves = 6;
    r.noiseRidge = 0.6;
    r.noiseWarp = 0.5;
    return r;
}

struct Named {
    const char* name;
    DustGeneratorRecipe (*make)();
};
const std::array<Named, 4> k_recipes{{
    {"bubble", [] { return DustGeneratorRecipe{}; }},
    {"filaments", filaments},
    {"globule", globule},
    {"cavity", cavity},
}};

}  // namespace

std::span<const std::string> recipeNames() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> n;
        for (const Named& r : k_recipes) n.emplace_back(r.name);
        return n;
    }();
    return names;
}

DustGeneratorRecipe namedRecipe(std::string_view name) {
    for (const Named& r : k_recipes)
        if (name == r.name) return r.make();
    std::string known;
    for (const std::string& n : recipeNames()) known += (known.empty() ? "" : ", ") + n;
    throw Error("unknown generator recipe '" + std::string(name) + "'" +
                didYouMean(name, recipeNames()) + "; known: " + known);
}

}  // namespace dustdome::scene
