#include "integrations/bluesky/geo.h"

#include <algorithm>
#include <cmath>

namespace skysep::bluesky {
namespace {

constexpr double kDeg = M_PI / 180.0;
// aero.py's constants.
constexpr double kR = 287.05287;
constexpr double kP0 = 101325.0;
constexpr double kRho0 = 1.225;
constexpr double kTstrat = 216.65;
constexpr double kGamma = 1.40;

double Temperature(double h) { return std::max(288.15 - 0.0065 * h, kTstrat); }

}  // namespace

LatLon ToLatLon(const LatLon& origin, double x_m, double y_m) {
  LatLon p;
  p.lat_deg = origin.lat_deg + y_m / kEarthRadiusM / kDeg;
  p.lon_deg = origin.lon_deg + x_m / (kEarthRadiusM * std::cos(origin.lat_deg * kDeg)) / kDeg;
  return p;
}

sim::Vec2 FromLatLon(const LatLon& origin, const LatLon& p) {
  double dlon = p.lon_deg - origin.lon_deg;
  dlon = std::fmod(dlon + 540.0, 360.0) - 180.0;  // across the antimeridian, as kwikdist
  return {dlon * kDeg * kEarthRadiusM * std::cos(origin.lat_deg * kDeg),
          (p.lat_deg - origin.lat_deg) * kDeg * kEarthRadiusM};
}

double KwikDistM(const LatLon& a, const LatLon& b) {
  const double dlat = (b.lat_deg - a.lat_deg) * kDeg;
  const double dlon = (std::fmod(b.lon_deg - a.lon_deg + 180.0, 360.0) - 180.0) * kDeg;
  const double c = std::cos((a.lat_deg + b.lat_deg) * kDeg * 0.5);
  return kEarthRadiusM * std::sqrt(dlat * dlat + dlon * dlon * c * c);
}

void Atmosphere(double h, double* p, double* rho) {
  const double t = Temperature(h);
  const double rhotrop = 1.225 * std::pow(t / 288.15, 4.256848030018761);
  const double dhstrat = std::max(0.0, h - 11000.0);
  *rho = rhotrop * std::exp(-dhstrat / 6341.552161);
  *p = *rho * kR * t;
}

double TasToCas(double tas, double h) {
  double p, rho;
  Atmosphere(h, &p, &rho);
  const double qdyn = p * (std::pow(1.0 + rho * tas * tas / (7.0 * p), 3.5) - 1.0);
  const double cas = std::sqrt(7.0 * kP0 / kRho0 * (std::pow(qdyn / kP0 + 1.0, 2.0 / 7.0) - 1.0));
  return tas < 0 ? -cas : cas;
}

double CasToTas(double cas, double h) {
  double p, rho;
  Atmosphere(h, &p, &rho);
  const double qdyn = kP0 * (std::pow(1.0 + kRho0 * cas * cas / (7.0 * kP0), 3.5) - 1.0);
  const double tas = std::sqrt(7.0 * p / rho * (std::pow(1.0 + qdyn / p, 2.0 / 7.0) - 1.0));
  return cas < 0 ? -tas : tas;
}

double MachToTas(double mach, double h) { return mach * std::sqrt(kGamma * kR * Temperature(h)); }

}  // namespace skysep::bluesky
