#include "dustdome/fisheye/resample.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"

#include <tbb/parallel_for.h>

#include <array>
#include <cmath>

namespace dustdome::fisheye {

image::Image resampleToDomemaster(const CubeMap& cube, const DomemasterSpec& spec,
                                  const ResampleOptions& options) {
    spec.validate();
    if (options.supersample < 1 || options.supersample > 16)
        throw Error("supersample must be in [1, 16] (got " + std::to_string(options.supersample) + ")");
    DD_CHECK(cube.size > 0 && cube.faces[0].channelCount() >= 3);
    const int n = options.supersample;
    const std::size_t channels = cube.faces[0].channelCount();
    image::Image out(spec.size, spec.size, {"R", "G", "B", "A"});
    tbb::parallel_for(0, spec.size, [&](int y) {
        std::vector<float> sample(channels);
        for (int x = 0; x < spec.size; ++x) {
            std::array<double, 4> sum{};
            for (int b = 0; b < n; ++b)
                for (int a = 0; a < n; ++a) {
                    const glm::dvec2 p(x + (a + 0.5) / n, y + (b + 0.5) / n);
                    const double alpha = rimAlpha(spec, p);
                    if (alpha <= 0.0) continue;
                    const auto dir = imageToDome(spec, p);
                    if (!dir) continue;
                    cube.sample(*dir, sample.data());
                    // A NaN or Inf texel in the bilinear footprint makes the lookup non-finite;
                    // that sample contributes black to its channel rather than poisoning the
                    // pixel (and the EXR frame) with NaN. The GPU path does the same.
                    for (int c = 0; c < 3; ++c) {
                        const float v = sample[std::size_t(c)];
                        if (std::isfinite(v)) sum[std::size_t(c)] += alpha * double(v);
                    }
                    sum[3] += alpha;
                }
            for (std::size_t c = 0; c < 4; ++c) out.at(x, y, c) = float(sum[c] / (n * n));
        }
    });
    return out;
}

}  // namespace dustdome::fisheye
