// integrator_style.h — the one table of how an integrator looks in every picture that compares
// integrators: its colour and its marker, the same in `partsim study`'s plots, in
// `partsim study SCENE`'s plot and in `partsim compare`'s tile labels. Keyed by the registry's
// names (solvers/registry.cpp); the colours are Okabe & Ito's colour-blind-safe palette
// ("Color Universal Design", 2008), its yellow darkened to read on white, and every entry
// has its own marker so the plots also read in grey.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/image.h"

namespace partsim {

enum class Marker { Circle, Square, TriangleUp, TriangleDown, Diamond, Pentagon, Ring };

struct IntegratorStyle {
  std::string_view name;  // the registry's integrator name
  std::array<std::uint8_t, 3> rgb;
  Marker marker;
};

// Every entry of the table, in the registry's order.
const std::vector<IntegratorStyle>& integratorStyles();
// The entry for `name`; a neutral grey circle for a name the table lacks (tests check that
// every registered integrator has its own entry).
IntegratorStyle integratorStyle(std::string_view name);

// "#rrggbb", as gnuplot's `lc rgb` reads it.
std::string hexColor(const std::array<std::uint8_t, 3>& rgb);
// gnuplot's point type for a marker (pngcairo: 7 filled circle, 5 filled square, 9 / 11
// filled triangles, 13 filled diamond, 15 filled pentagon, 6 open circle).
int gnuplotPointType(Marker m);

// Draws the marker, filled (Ring: a ring of width r/3), centred at (cx, cy) with
// circumradius r pixels, clipped to the image: the swatch in `compare`'s tile labels.
void drawMarker(Image& img, int cx, int cy, int r, Marker m,
                const std::array<std::uint8_t, 3>& rgb);

}  // namespace partsim
