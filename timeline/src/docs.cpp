#include "dustdome/timeline/docs.h"

#include "dustdome/timeline/curve.h"
#include "dustdome/timeline/schema.h"

namespace dustdome::timeline {

namespace {
std::string typeText(const ParamDecl& p) {
    std::string t(toString(p.type));
    if (p.type == ParamType::Enum || p.type == ParamType::EnumList) {
        t += ": ";
        for (std::size_t i = 0; i < p.choices.size(); ++i) t += (i ? ", " : "") + p.choices[i];
    }
    return t;
}
std::string cell(std::string_view s) {
    std::string o;
    for (char c : s) {
        if (c == '|')
            o += "\\|";
        else
            o += c;
    }
    return o;
}
}  // namespace

std::string showFormatReference() {
    std::string o;
    o += "Generated from the parameter declarations in timeline/src/schema.cpp by\n";
    o += "`dustdome docs show-format --update docs/show-format.md`; do not edit by hand.\n";
    o += "*anim*: the parameter takes a constant or keyframes (see above). A default of - means\n";
    o += "none (the parameter is required where it says so, otherwise optional).\n";
    for (const SectionDecl& s : sections()) {
        o += "\n### " + (s.path.empty() ? std::string("top level")
                                        : "`" + std::string(s.path) + (s.list ? "[]`" : "`"));
        o += "\n\n" + std::string(s.doc) + "\n\n";
        bool any = false;
        for (const ParamDecl& p : parameters()) {
            if (p.section != s.path) continue;
            if (!any) {
                o += "| key | type | anim | default | range | unit | meaning |\n";
                o += "|---|---|---|---|---|---|---|\n";
                any = true;
            }
            o += "| `" + std::string(p.key) + "` | " + cell(typeText(p)) + " | " +
                 (p.animatable ? "yes" : "no") + " | " +
                 (p.required               ? std::string("required")
                  : p.defaultValue.empty() ? std::string("-")
                                           : "`" + cell(p.defaultValue) + "`") +
                 " | " + cell(p.range.describe()) + " | " + cell(p.unit) + " | " + cell(p.doc) +
                 " |\n";
        }
        if (!any) o += "(Only subsections.)\n";
    }
    o += "\n### Interpolation modes (`interp`)\n\n| name | meaning |\n|---|---|\n";
    for (const InterpolationName& i : interpolationNames())
        o += "| `" + std::string(i.name) + "` | " + cell(i.doc) + " |\n";
    return o;
}

std::optional<std::string> updateShowFormatDocument(std::string_view document) {
    const std::size_t b = document.find(k_referenceBegin);
    const std::size_t e = document.find(k_referenceEnd);
    if (b == std::string_view::npos || e == std::string_view::npos || e < b) return std::nullopt;
    std::string out(document.substr(0, b + k_referenceBegin.size()));
    out += "\n" + showFormatReference();
    out += document.substr(e);
    return out;
}

}  // namespace dustdome::timeline
