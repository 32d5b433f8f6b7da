// The inextensible elastica of a clamped cantilever strip under its own weight (Peirce 1930; the ASTM D1388
// cantilever test): D theta''(s) + w (L - s) cos theta(s) = 0, theta(0) = 0 (clamped horizontally),
// theta'(L) = 0 (free tip, no moment), theta the downward slope at arc length s, D the flexural rigidity per
// width (N m) and w the weight per area (N/m^2). Solved by shooting on theta'(0) with RK4.
#pragma once

namespace sbd_cloth {

struct ElasticaShape {
  double tip_deflection;  ///< vertical drop of the tip below the clamp, m
  double tip_reach;       ///< horizontal distance of the tip from the clamp, m
  double root_curvature;  ///< theta'(0), 1/m
  /// Angle of the chord from the clamp to the tip below the horizontal, rad (41.5 deg in the Peirce test
  /// at overhang = 2 c).
  double chordAngle() const;
};

/// The cantilever of length L (m) with rigidity D (N m) and weight per area w (N/m^2); `steps` RK4 steps.
ElasticaShape solveCantileverElastica(double length, double rigidity, double weight_per_area, int steps = 4000);

/// The overhang length at which the tip chord reaches `chord_angle` (rad) for bending length c = (D/w)^(1/3):
/// the exact elastica version of Peirce's reading (he takes overhang = 2 c at 41.5 deg).
double overhangAtChordAngle(double bending_length, double chord_angle);

}  // namespace sbd_cloth
