// BlueSky's earth and atmosphere, as its code computes them (TUDelft-CNS-ATM/bluesky 22fdf9e3:
// bluesky/tools/geo/_geo.py, bluesky/tools/aero.py), so that a scenario skysep writes starts in
// BlueSky exactly where it starts in skysep.
#pragma once

#include "common/sim/geometry.h"

namespace skysep::bluesky {

inline constexpr double kEarthRadiusM = 6371000.0;  // kwikqdrdist's `re` and aero's Rearth
inline constexpr double kFootM = 0.3048;
inline constexpr double kKnotMps = 0.514444;
inline constexpr double kNauticalMileM = 1852.0;

struct LatLon {
  double lat_deg = 0;
  double lon_deg = 0;
};

// Equirectangular projection about `origin`: y = R dlat, x = R dlon cos(lat0). BlueSky's conflict
// detection measures distances with kwikqdrdist (the same flat earth with cos of the pair's mean
// latitude), so about an origin on the equator its distances are skysep's within 1 - cos(lat),
// 5e-5 over a 10,000 km^2 airspace; away from it the error grows as tan(lat0) dlat
// (MaxDistanceError measures it for a scene).
LatLon ToLatLon(const LatLon& origin, double x_m, double y_m);
sim::Vec2 FromLatLon(const LatLon& origin, const LatLon& p);

// BlueSky's kwikdist, metres.
double KwikDistM(const LatLon& a, const LatLon& b);

// ISA up to 22 km as aero.vatmos: pressure (Pa), density (kg/m^3) at altitude h (m).
void Atmosphere(double h_m, double* p, double* rho);
// aero.vtas2cas and aero.vcas2tas, m/s at altitude h (m).
double TasToCas(double tas, double h_m);
double CasToTas(double cas, double h_m);
// aero.vmach2tas.
double MachToTas(double mach, double h_m);

}  // namespace skysep::bluesky
