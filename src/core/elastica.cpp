#include <sbd_cloth/core/elastica.h>

#include <cmath>
#include <stdexcept>

namespace sbd_cloth {
namespace {

struct State {
  double theta, kappa, x, z;
};

/// Integrates from s = 0 with theta'(0) = kappa0 and returns the state at s = L (z is the drop).
State integrate(double length, double load, double kappa0, int steps) {
  // theta'' = -(w/D) (L - s) cos theta; load = w / D.
  auto derivative = [&](double s, const State& y) {
    return State{y.kappa, -load * (length - s) * std::cos(y.theta), std::cos(y.theta), std::sin(y.theta)};
  };
  State y{0.0, kappa0, 0.0, 0.0};
  const double ds = length / steps;
  for (int i = 0; i < steps; ++i) {
    const double s = i * ds;
    auto add = [](const State& a, const State& b, double f) {
      return State{a.theta + f * b.theta, a.kappa + f * b.kappa, a.x + f * b.x, a.z + f * b.z};
    };
    const State k1 = derivative(s, y);
    const State k2 = derivative(s + 0.5 * ds, add(y, k1, 0.5 * ds));
    const State k3 = derivative(s + 0.5 * ds, add(y, k2, 0.5 * ds));
    const State k4 = derivative(s + ds, add(y, k3, ds));
    y.theta += ds / 6.0 * (k1.theta + 2 * k2.theta + 2 * k3.theta + k4.theta);
    y.kappa += ds / 6.0 * (k1.kappa + 2 * k2.kappa + 2 * k3.kappa + k4.kappa);
    y.x += ds / 6.0 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x);
    y.z += ds / 6.0 * (k1.z + 2 * k2.z + 2 * k3.z + k4.z);
  }
  return y;
}

}  // namespace

double ElasticaShape::chordAngle() const { return std::atan2(tip_deflection, tip_reach); }

ElasticaShape solveCantileverElastica(double length, double rigidity, double weight_per_area, int steps) {
  if (!(length > 0.0 && rigidity > 0.0 && weight_per_area >= 0.0 && steps >= 10)) {
    throw std::invalid_argument("elastica: length and rigidity must be > 0, weight >= 0, steps >= 10");
  }
  const double load = weight_per_area / rigidity;
  // theta'(L) as a function of theta'(0) is increasing; the root lies in [0, load L^2 / 2] (the linear
  // root curvature, which is an upper bound because cos theta <= 1). Bisection to machine precision.
  double low = 0.0, high = 0.5 * load * length * length + 1e-300;
  for (int i = 0; i < 200 && high - low > 1e-15 * high; ++i) {
    const double mid = 0.5 * (low + high);
    (integrate(length, load, mid, steps).kappa > 0.0 ? high : low) = mid;
  }
  const State tip = integrate(length, load, 0.5 * (low + high), steps);
  return {tip.z, tip.x, 0.5 * (low + high)};
}

double overhangAtChordAngle(double bending_length, double chord_angle) {
  // The chord angle depends on L / c only and grows with it (to 80 deg at L / c = 6, beyond any fabric
  // test): bisection on L / c.
  double low = 0.1, high = 6.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (low + high);
    (solveCantileverElastica(mid, 1.0, 1.0, 2000).chordAngle() > chord_angle ? high : low) = mid;
  }
  return 0.5 * (low + high) * bending_length;
}

}  // namespace sbd_cloth
