#pragma once
// Effective temperatures by MK spectral type and luminosity class, so that a show may give a star
// as "B1V", "K3III" or "M2Iab" instead of a temperature; its color then follows from the
// temperature (star_color.h). The tables (below) list temperatures at some subtypes
// of each class; a type between two listed ones gets the temperature interpolated linearly in
// log T over the subtype (docs/optics.md "Star colours").
//
// Sources: dwarfs (V), Pecaut & Mamajek (2013, ApJS 208, 9, Table 5, as updated online; the
// values quoted in shared/DESIGN.md); giants (III) and supergiants (I, Ia, Iab, Ib),
// Schmidt-Kaler (1982, Landolt-Börnstein VI/2b) as tabulated in Allen's Astrophysical
// Quantities (4th ed., Cox 2000, Table 15.7).
#include "dustdome/base/suggest.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace dustdome::optics {

enum class LuminosityClass { Ia, Iab, Ib, I, II, III, IV, V };

// A parsed spectral type: class letter O B A F G K M, subtype in [0, 10) (decimals allowed,
// "B0.5"), luminosity class.
struct SpectralType {
    char letter = 'G';
    double subtype = 2.0;
    LuminosityClass luminosityClass = LuminosityClass::V;
};

// "B1V", "B0.5Ia", "K3 III", "M2Iab": a letter, a subtype (digits, optionally a decimal
// fraction), optional spaces, a luminosity class (Ia, Iab, Ib, I, II, III, IV, V). Nothing when
// the text is not of that form.
inline std::optional<SpectralType> parseSpectralType(std::string_view text);

// The effective temperature of a spectral type, or nothing when the text is not a spectral type
// or lies outside the tables (O3 to M9 for dwarfs, O3 to M5 for the other classes).
inline std::optional<double> spectralTypeTemperature(std::string_view text);

// What the tables cover, for messages: "O3-M9 V, O3-M5 IV, III, II, Ib, Iab, Ia, I; e.g. ...".
inline std::string spectralTypeCoverage();

// Types to suggest for a misspelling (didYouMean): every whole subtype of every class in the
// tables, dwarfs first.
inline const std::vector<std::string>& spectralTypeSuggestions();

// What to suggest for a text that is not a type of the tables: for a well-formed type beyond
// them ("M7III", "O2V"), the nearest of its class that they cover ("M5III", "O3V"); otherwise
// the closest spelling among spectralTypeSuggestions() (base/suggest.h), or "" if none is close.
inline std::string spectralTypeSuggestion(std::string_view text);
// " (did you mean 'M5III'?)" from spectralTypeSuggestion, or "": for appending to a message.
inline std::string spectralTypeDidYouMean(std::string_view text);

// ---- implementation (header-only: timeline/ uses it without linking core/optics) ----
namespace spectral_detail {

// A table entry: the position in the spectral sequence (10 per letter: O0 = 0, B0 = 10, A0 = 20,
// F0 = 30, G0 = 40, K0 = 50, M0 = 60, plus the subtype) and the effective temperature.
struct Node {
    double index;
    double temperatureK;
};

inline constexpr std::string_view k_letters = "OBAFGKM";

// Dwarfs (V): Pecaut & Mamajek 2013, Table 5 (the values of shared/DESIGN.md among them).
inline constexpr std::array<Node, 29> k_dwarfs{{
    {3, 44900}, {4, 42900}, {5, 41400}, {7, 37900}, {9, 33300},            // O3 O4 O5 O7 O9
    {10, 31400}, {11, 26000}, {12, 20600}, {13, 17000}, {15, 15700},       // B0 B1 B2 B3 B5
    {18, 12300}, {19, 10700},                                              // B8 B9
    {20, 9700}, {22, 8800}, {25, 8100},                                    // A0 A2 A5
    {30, 7220}, {35, 6510},                                                // F0 F5
    {40, 5920}, {42, 5770}, {45, 5660}, {48, 5490},                        // G0 G2 G5 G8
    {50, 5280}, {52, 5040}, {55, 4440}, {57, 4050},                        // K0 K2 K5 K7
    {60, 3850}, {62, 3560}, {65, 3060}, {69, 2380},                        // M0 M2 M5 M9
}};

// Giants (III): Schmidt-Kaler 1982 via Allen's Astrophysical Quantities, Table 15.7, from G0.
// Earlier, the dwarfs' (columnTemperature): at a given type O to F giants are within a few per
// cent of the dwarfs' temperature, and the colour of a hot star changes little with it.
inline constexpr std::array<Node, 9> k_giants{{
    {40, 5850}, {45, 5050}, {48, 4800},   // G0 G5 G8
    {50, 4660}, {52, 4390}, {55, 4050},   // K0 K2 K5
    {60, 3690}, {62, 3540}, {65, 3380},   // M0 M2 M5
}};

// Supergiants (I, Ia, Iab, Ib): the same source, from B0; O types, the dwarfs'.
inline constexpr std::array<Node, 21> k_supergiants{{
    {10, 26000}, {12, 17600}, {15, 13600}, {18, 11100},   // B0 B2 B5 B8
    {20, 9980}, {22, 9380}, {25, 8610},                   // A0 A2 A5
    {30, 7460}, {32, 7030}, {35, 6370}, {38, 5750},       // F0 F2 F5 F8
    {40, 5370}, {42, 5190}, {45, 4930}, {48, 4700},       // G0 G2 G5 G8
    {50, 4550}, {52, 4310}, {55, 3990},                   // K0 K2 K5
    {60, 3620}, {62, 3370}, {65, 2880},                   // M0 M2 M5
}};

// ln T interpolated linearly in the sequence index between the nodes around it; nothing outside
// [first, last].
inline std::optional<double> interpolate(std::span<const Node> nodes, double index) {
    if (index < nodes.front().index || index > nodes.back().index) return std::nullopt;
    for (std::size_t i = 1; i < nodes.size(); ++i)
        if (index <= nodes[i].index) {
            const Node& a = nodes[i - 1];
            const Node& b = nodes[i];
            if (index == b.index) return b.temperatureK;  // a listed type: the table's value
            if (index == a.index) return a.temperatureK;
            const double f = (index - a.index) / (b.index - a.index);
            return std::exp((1.0 - f) * std::log(a.temperatureK) + f * std::log(b.temperatureK));
        }
    return nodes.front().temperatureK;  // only one node
}

// A column that starts later than the dwarfs' takes the dwarfs' values before its first node.
inline std::optional<double> columnTemperature(std::span<const Node> nodes, double index) {
    if (index < nodes.front().index) return interpolate(k_dwarfs, index);
    return interpolate(nodes, index);
}

inline std::optional<double> classTemperature(LuminosityClass c, double index) {
    auto mean = [](std::optional<double> a, std::optional<double> b) -> std::optional<double> {
        if (!a || !b) return std::nullopt;
        return std::sqrt(*a * *b);  // halfway in ln T
    };
    switch (c) {
        case LuminosityClass::V: return interpolate(k_dwarfs, index);
        // Subgiants and bright giants: halfway (in ln T) between the classes on either side.
        case LuminosityClass::IV:
            return mean(interpolate(k_dwarfs, index), columnTemperature(k_giants, index));
        case LuminosityClass::III: return columnTemperature(k_giants, index);
        case LuminosityClass::II:
            return mean(columnTemperature(k_giants, index), columnTemperature(k_supergiants, index));
        case LuminosityClass::Ia:
        case LuminosityClass::Iab:
        case LuminosityClass::Ib:
        case LuminosityClass::I: return columnTemperature(k_supergiants, index);
    }
    return std::nullopt;
}

struct ClassName {
    std::string_view name;
    LuminosityClass value;
};
// The classes' names (matched whole), in the order suggestions list them: dwarfs first.
inline constexpr std::array<ClassName, 8> k_classNames{{
    {"V", LuminosityClass::V},
    {"III", LuminosityClass::III},
    {"Iab", LuminosityClass::Iab},
    {"Ia", LuminosityClass::Ia},
    {"Ib", LuminosityClass::Ib},
    {"I", LuminosityClass::I},
    {"II", LuminosityClass::II},
    {"IV", LuminosityClass::IV},
}};

}  // namespace spectral_detail

inline std::optional<SpectralType> parseSpectralType(std::string_view text) {
    if (text.empty()) return std::nullopt;
    SpectralType t;
    if (spectral_detail::k_letters.find(text[0]) == std::string_view::npos) return std::nullopt;
    t.letter = text[0];
    std::size_t i = 1;
    const std::size_t digits = i;
    while (i < text.size() && text[i] >= '0' && text[i] <= '9') ++i;
    if (i == digits) return std::nullopt;
    if (i < text.size() && text[i] == '.') {
        const std::size_t fraction = ++i;
        while (i < text.size() && text[i] >= '0' && text[i] <= '9') ++i;
        if (i == fraction) return std::nullopt;
    }
    t.subtype = std::strtod(std::string(text.substr(1, i - 1)).c_str(), nullptr);
    if (!(t.subtype < 10.0)) return std::nullopt;
    while (i < text.size() && text[i] == ' ') ++i;
    const std::string_view rest = text.substr(i);
    for (const spectral_detail::ClassName& c : spectral_detail::k_classNames)
        if (rest == c.name) {
            t.luminosityClass = c.value;
            return t;
        }
    return std::nullopt;
}

inline std::optional<double> spectralTypeTemperature(std::string_view text) {
    const std::optional<SpectralType> t = parseSpectralType(text);
    if (!t) return std::nullopt;
    const double index = 10.0 * double(spectral_detail::k_letters.find(t->letter)) + t->subtype;
    return spectral_detail::classTemperature(t->luminosityClass, index);
}

inline std::string spectralTypeCoverage() {
    return "O3-M9 V, O3-M5 IV, III, II, Ib, Iab, Ia, I; e.g. B1V, K3III, M2Iab";
}

inline const std::vector<std::string>& spectralTypeSuggestions() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> out;
        for (const spectral_detail::ClassName& c : spectral_detail::k_classNames)
            for (std::size_t l = 0; l < spectral_detail::k_letters.size(); ++l)
                for (int s = 0; s < 10; ++s) {
                    const std::string name = std::string(1, spectral_detail::k_letters[l]) + std::to_string(s) + std::string(c.name);
                    if (spectralTypeTemperature(name)) out.push_back(name);
                }
        return out;
    }();
    return names;
}

inline std::string spectralTypeSuggestion(std::string_view text) {
    if (const std::optional<SpectralType> t = parseSpectralType(text)) {
        const double last = t->luminosityClass == LuminosityClass::V ? spectral_detail::k_dwarfs.back().index
                                                                      : spectral_detail::k_giants.back().index;
        const double index = 10.0 * double(spectral_detail::k_letters.find(t->letter)) + t->subtype;
        const int nearest = int(std::clamp(index, spectral_detail::k_dwarfs.front().index, last));
        std::string name = std::string(1, spectral_detail::k_letters[std::size_t(nearest / 10)]) +
                           std::to_string(nearest % 10);
        for (const spectral_detail::ClassName& c : spectral_detail::k_classNames)
            if (c.value == t->luminosityClass) return name + std::string(c.name);
    }
    return closestMatch(text, spectralTypeSuggestions());
}

inline std::string spectralTypeDidYouMean(std::string_view text) {
    const std::string s = spectralTypeSuggestion(text);
    return s.empty() ? std::string() : " (did you mean '" + s + "'?)";
}

}  // namespace dustdome::optics
