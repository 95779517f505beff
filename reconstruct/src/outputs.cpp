#include "dustdome/reconstruct/outputs.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "dustdome/image/exr.h"
#include "dustdome/volumes/axisymmetric.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace dustdome::reconstruct {

namespace {

image::Image mapImage(const Map& m, double scale) {
    image::Image img(m.nr, m.nz, {"Y"});
    for (int iz = 0; iz < m.nz; ++iz)
        for (int ir = 0; ir < m.nr; ++ir)  // top row: +z
            img.at(ir, m.nz - 1 - iz, 0) = float(scale * m.at(ir, iz));
    return img;
}

image::Image imageOf(const std::vector<double>& v, int w, int h) {
    image::Image img(w, h, {"Y"});
    for (std::size_t i = 0; i < v.size(); ++i) img.pixels[i] = float(v[i]);
    return img;
}

std::string vec3(const glm::dvec3& v) {
    std::ostringstream s;
    s << std::setprecision(6) << "[" << v.x << ", " << v.y << ", " << v.z << "]";
    return s.str();
}

volumes::Box volumeBox(const Reconstruction& r, double scale) {
    volumes::AxisymmetricPlacement p;
    p.inclinationDeg = r.geometry.inclinationDeg;
    p.orientationDeg = r.geometry.orientationDeg;
    const glm::dvec3 a = p.axis();
    const double R = r.nebula.gas.radius, H = r.nebula.gas.halfHeight;
    glm::dvec3 half;
    // The revolved cylinder r ≤ R, |z| ≤ H extends |a_k| H + sqrt(1 - a_k²) R along axis k.
    for (int k = 0; k < 3; ++k)
        half[k] = (std::abs(a[k]) * H + std::sqrt(std::max(0.0, 1.0 - a[k] * a[k])) * R) * scale;
    return {-half, 2.0 * half};
}

}  // namespace

volumes::Volume revolvedVolume(const Reconstruction& r, const OutputOptions& o) {
    const volumes::Box box = volumeBox(r, o.parsecsPerUnit);
    const double longest = std::max({box.size.x, box.size.y, box.size.z});
    const volumes::GridDims dims{
        std::max(1, int(std::lround(o.volumeResolution * box.size.x / longest))),
        std::max(1, int(std::lround(o.volumeResolution * box.size.y / longest))),
        std::max(1, int(std::lround(o.volumeResolution * box.size.z / longest)))};
    volumes::AxisymmetricPlacement p;
    p.inclinationDeg = r.geometry.inclinationDeg;
    p.orientationDeg = r.geometry.orientationDeg;
    // Map values are per map unit; the grids store per parsec.
    Map dust = r.nebula.dust, gas = r.nebula.gas;
    for (double& v : dust.values) v *= r.nebula.scalars.dustScale / o.parsecsPerUnit;
    for (double& v : gas.values) v *= r.nebula.scalars.emissionScale / o.parsecsPerUnit;
    dust.radius = gas.radius = dust.radius * o.parsecsPerUnit;
    dust.halfHeight = gas.halfHeight = dust.halfHeight * o.parsecsPerUnit;
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    volumes::Volume v;
    v.dust = volumes::revolveMap(dust.toVolumesMap(), p, dims, box, budget, "reconstructed dust");
    v.emission =
        volumes::revolveEmission(gas.toVolumesMap(), p, glm::vec3(1.0f), dims, box, budget);
    return v;
}

std::string reportText(const Reconstruction& r) {
    std::ostringstream s;
    s << std::setprecision(6);
    s << "pipeline: " << pipelineName(r.pipeline) << "\n";
    s << "image: " << r.geometry.width << "x" << r.geometry.height << ", map " << r.nebula.gas.nr
      << "x" << r.nebula.gas.nz << " (r x z)\n";
    s << "star (centre): pixel " << r.geometry.centerX << ", " << r.geometry.centerY
      << (r.centerEstimated ? " (centroid of the first image)" : " (given)") << "\n";
    for (const auto& [name, b] :
         {std::pair{"first", &r.firstBackground}, std::pair{"visible", &r.visibleBackground}})
        s << name << " image background: level " << b->level << ", noise " << b->sigma
          << " per pixel (units of the peak; " << b->pixels << " pixels, sigma-clipped)"
          << (r.backgroundSubtracted ? ", subtracted" : ", not subtracted") << "\n";
    s << "inclination: " << r.geometry.inclinationDeg;
    if (r.inclinationProfile.empty())
        s << " deg (given)\n";
    else
        s << " deg (delta chi2 <= " << r.chi2Threshold << ": " << r.inclinationLowDeg
          << " to " << r.inclinationHighDeg << "; noise " << r.noiseFirst << " / " << r.noiseVisible
          << ", trial scatter " << r.chi2Scatter << ")\n";
    s << "orientation: " << r.geometry.orientationDeg << " deg (covariance estimate "
      << r.initialOrientationDeg << ")\n";
    s << "emission scale k_e: " << r.nebula.scalars.emissionScale << "\n";
    s << "dust scale k_d: " << r.nebula.scalars.dustScale << "\n";
    s << "star luminosity: " << r.nebula.scalars.starLuminosity << "\n";
    s << "first image: loss " << r.first.loss << ", rms " << r.first.rms << "\n";
    s << "visible image: loss " << r.visible.loss << ", rms " << r.visible.rms << "\n";
    s << "evaluations: " << r.evaluations << "\n";
    if (r.chosenEnd && r.otherEnd)
        s << "axis end: orientation " << r.chosenEnd->orientationDeg << " deg toward the viewer (visible chi2 "
          << r.chosenEnd->chi2 << "); the other end, " << r.otherEnd->orientationDeg
          << " deg, fits the visible image worse by delta chi2 " << r.otherEnd->deltaChi2
          << " (both fitted at the end level with the end prior)\n";
    s << "final fit " << (r.converged ? "converged" : "stopped at its iteration budget") << "\n";
    for (const Reconstruction::AxisCandidate& a : r.axisCandidates)
        s << "axis candidate: orientation " << a.orientationDeg << " deg, inclination "
          << a.inclinationDeg << " deg: chi2 first " << a.firstChi2 << " + visible "
          << a.visibleChi2 << " = " << a.firstChi2 + a.visibleChi2 << "\n";
    for (const Reconstruction::Phase& p : r.phases)
        s << "phase " << p.name << ": " << p.evaluations << " evaluations, " << p.seconds
          << " s\n";
    const auto table = [&](const char* title, const std::vector<AngleTrial>& trials) {
        if (trials.empty()) return;
        s << title
          << " (inclination, orientation deg; loss per pixel: first, visible; chi2, delta chi2; "
             "converged):\n";
        for (const AngleTrial& t : trials)
            s << "  " << t.inclinationDeg << " " << t.orientationDeg << " " << t.firstLoss << " "
              << t.visibleLoss << " " << t.chi2 << " " << t.deltaChi2 << " "
              << (t.converged ? "yes" : "no") << "\n";
    };
    if (r.firstProfile.empty()) {
        table("inclination profile of the first image, at the profile level", r.inclinationProfile);
    } else {
        table(
            "inclination profile of the visible image (the first map fitted at each trial), at "
            "the end level",
            r.inclinationProfile);
        table("inclination scan of the first image, at the profile level", r.firstProfile);
    }
    table("orientation trials of the first image, at the search level", r.orientationProfile);
    return s.str();
}

std::string writeOutputs(const std::filesystem::path& dir, const Reconstruction& r,
                         const OutputOptions& o) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec)
        throw Error("reconstruct: cannot create the output folder " + dir.string() + ": " +
                    ec.message());
    image::ExrWriteOptions exr;
    exr.pixelType = image::ExrPixelType::Float;
    image::writeExr(dir / "gas_map.exr", mapImage(r.nebula.gas, r.nebula.scalars.emissionScale),
                    exr);
    image::writeExr(dir / "dust_map.exr", mapImage(r.nebula.dust, r.nebula.scalars.dustScale), exr);
    image::writeExr(dir / "first_model.exr",
                    imageOf(r.first.rendered, r.geometry.width, r.geometry.height), exr);
    image::writeExr(dir / "visible_model.exr",
                    imageOf(r.visible.rendered, r.geometry.width, r.geometry.height), exr);
    const volumes::Volume v = revolvedVolume(r, o);
    volumes::writeVolume(dir / "nebula.vdb", v);

    // The show: the observed view first (camera on +Z, axisymmetric.h), then the nebula seen
    // from other inclinations (paper 001 Fig. 12) on a path around it, ending where it began.
    const volumes::Box& box = v.dust.box();
    const double d = 1.5 * std::max({box.size.x, box.size.y, box.size.z});
    std::ostringstream s;
    s << std::setprecision(8);
    s << "# Written by dustdome reconstruct: the reconstructed nebula, first from the telescope's\n"
         "# view (+Z), then from other inclinations on a path around it (paper 001 Fig. 12).\n"
         "version: 1\n"
         "show: {name: reconstruction, fps: 30, duration: 12}\n"
         "dome: {size: 1024, tilt: 0}\n"
         "camera:\n"
         "  position:\n"
         "    keys:\n"
      << "      - {t: 0, value: " << vec3({0, 0, d}) << "}\n"
      << "      - {t: 3, value: " << vec3({d, 0.3 * d, 0}) << "}\n"
      << "      - {t: 6, value: " << vec3({0, 0.6 * d, -d}) << "}\n"
      << "      - {t: 9, value: " << vec3({-d, 0.3 * d, 0}) << "}\n"
      << "      - {t: 12, value: " << vec3({0, 0, d}) << "}\n"
      << "    interp: catmull_rom\n"
         "  look_at: [0, 0, 0]\n"
         "  up: [0, 1, 0]\n"
         "nebula:\n"
         "  dust:\n"
         "    density: 1\n"
      << "    box: {origin: " << vec3(box.origin) << ", size: " << vec3(box.size) << "}\n"
      << "    file: nebula.vdb\n"
         "  emission:\n"
         "    file: nebula.vdb\n"
         "    strength: 30            # illustrative: brings the fitted emission to the\n"
         "    color: [1, 0.3, 0.25]   # exposure of a dim star; H-alpha red (the fit is "
         "monochrome)\n"
         "  optics: {albedo: "
      << r.nebula.optics.albedo << ", g: " << r.nebula.optics.g
      << ", rv: 3.1}\n"
         "stars:\n"
         "  - {name: central, position: [0, 0, 0], spectral_type: O7V, luminosity: 1}\n"
         "quality: {preset: preview}\n"
         "output: {directory: renders}\n";
    writeFileAtomically(dir / "nebula_show.yaml", s.str());
    const std::string report = reportText(r);
    writeFileAtomically(dir / "report.txt", report);
    return report;
}

}  // namespace dustdome::reconstruct
