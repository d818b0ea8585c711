#pragma once
/// @file env/mujoco/models.hpp
/// MJCF documents of the four Gym locomotion robots, generated from parameter tables (the
/// numbers of gym's v2/v3 models: geometry, joint ranges, gains, solver defaults).
///
/// Hopper and Walker2d are written in *global* coordinates (`coordinate="global"`, still
/// accepted by MuJoCo 2.2.2), so MuJoCo's compiler performs the global→local conversion in
/// double arithmetic exactly as it does for gym's files. HalfCheetah and Ant use local
/// coordinates as gym does. Only dynamics-relevant elements are emitted (no lights, materials).
///
/// `legacy_mass = true` reproduces the masses of MuJoCo ≤ 2.1.0 (mujoco-py 1.50/2.0), which
/// computed a capsule's inertia as that of a cylinder of length 2·half + r: every capsule keeps
/// colliding with `mass="0"` and a non-colliding ballast cylinder of half-length half + r/2
/// takes its place in the inertia computation.

#include <array>
#include <charconv>
#include <cmath>
#include <string>

namespace synthrl::mujoco {

namespace detail {

struct V3 {
  double x, y, z;
};

/// Shortest decimal that reads back as the same double.
inline std::string num(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}
inline std::string vec(V3 v) { return num(v.x) + " " + num(v.y) + " " + num(v.z); }

/// A capsule given by its end points (collision), plus its ballast cylinder in legacy mode.
inline std::string capsule_fromto(const std::string& name, V3 from, V3 to, double r,
                                  const std::string& extra, bool legacy) {
  std::string s = "<geom name=\"" + name + "\" type=\"capsule\" fromto=\"" + vec(from) + " " +
                  vec(to) + "\" size=\"" + num(r) + "\"" + extra;
  if (!legacy) return s + "/>\n";
  s += " mass=\"0\"/>\n";
  const double dx = to.x - from.x, dy = to.y - from.y, dz = to.z - from.z;
  const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double e = 0.5 * r / len;
  const V3 f{from.x - e * dx, from.y - e * dy, from.z - e * dz};
  const V3 t{to.x + e * dx, to.y + e * dy, to.z + e * dz};
  s += "<geom name=\"" + name + "_ballast\" type=\"cylinder\" fromto=\"" + vec(f) + " " + vec(t) +
       "\" size=\"" + num(r) + "\" contype=\"0\" conaffinity=\"0\"/>\n";
  return s;
}

/// A capsule given by centre, rotation about +y (radians) and half-length.
inline std::string capsule_posrot(const std::string& name, V3 pos, double rot_y, double r,
                                  double half, bool legacy) {
  const std::string place = "pos=\"" + vec(pos) + "\" axisangle=\"0 1 0 " + num(rot_y) + "\"";
  std::string s = "<geom name=\"" + name + "\" type=\"capsule\" " + place + " size=\"" + num(r) +
                  " " + num(half) + "\"";
  if (!legacy) return s + "/>\n";
  s += " mass=\"0\"/>\n";
  s += "<geom name=\"" + name + "_ballast\" type=\"cylinder\" " + place + " size=\"" + num(r) +
       " " + num(half + 0.5 * r) + "\" contype=\"0\" conaffinity=\"0\"/>\n";
  return s;
}

inline std::string root_planar_joints(const std::string& hinge_pos, const std::string& z_ref) {
  const std::string common = " armature=\"0\" damping=\"0\" stiffness=\"0\" limited=\"false\"";
  return "<joint name=\"rootx\" type=\"slide\" axis=\"1 0 0\" pos=\"0 0 0\"" + common + "/>\n" +
         "<joint name=\"rootz\" type=\"slide\" axis=\"0 0 1\" pos=\"0 0 0\"" + z_ref + common +
         "/>\n" + "<joint name=\"rooty\" type=\"hinge\" axis=\"0 1 0\" pos=\"" + hinge_pos + "\"" +
         common + "/>\n";
}

inline std::string motor(const std::string& joint, double gear) {
  return "<motor joint=\"" + joint + "\" gear=\"" + num(gear) +
         "\" ctrllimited=\"true\" ctrlrange=\"-1 1\"/>\n";
}

/// One planar leg of Hopper/Walker2d in global coordinates (thigh, leg, foot).
struct PlanarLeg {
  const char* suffix;
  double foot_back, foot_front;  // foot capsule x extent (from, to)
  double foot_body_x;            // foot body origin x
  double foot_radius, foot_friction;
};

inline std::string planar_leg(const PlanarLeg& p, bool legacy) {
  const std::string sfx = p.suffix;
  std::string s;
  s += "<body name=\"thigh" + sfx + "\" pos=\"0 0 1.05\">\n";
  s += "<joint name=\"thigh" + sfx +
       "_joint\" type=\"hinge\" axis=\"0 -1 0\" pos=\"0 0 1.05\" range=\"-150 0\"/>\n";
  s += capsule_fromto("thigh" + sfx + "_geom", {0, 0, 1.05}, {0, 0, 0.6}, 0.05, " friction=\"0.9\"",
                      legacy);
  s += "<body name=\"leg" + sfx + "\" pos=\"0 0 0.35\">\n";
  s += "<joint name=\"leg" + sfx +
       "_joint\" type=\"hinge\" axis=\"0 -1 0\" pos=\"0 0 0.6\" range=\"-150 0\"/>\n";
  s += capsule_fromto("leg" + sfx + "_geom", {0, 0, 0.6}, {0, 0, 0.1}, 0.04, " friction=\"0.9\"",
                      legacy);
  s += "<body name=\"foot" + sfx + "\" pos=\"" + num(p.foot_body_x) + " 0 0\">\n";
  s += "<joint name=\"foot" + sfx +
       "_joint\" type=\"hinge\" axis=\"0 -1 0\" pos=\"0 0 0.1\" range=\"-45 45\"/>\n";
  s += capsule_fromto("foot" + sfx + "_geom", {p.foot_back, 0, 0.1}, {p.foot_front, 0, 0.1},
                      p.foot_radius, " friction=\"" + num(p.foot_friction) + "\"", legacy);
  s += "</body>\n</body>\n</body>\n";
  return s;
}

}  // namespace detail

/// Gym Hopper (v2/v3): global coordinates, degrees, RK4, dt 0.002, gear 200.
inline std::string hopper_mjcf(bool legacy_mass = false) {
  using namespace detail;
  std::string s =
      "<mujoco model=\"hopper\">\n"
      "<compiler angle=\"degree\" coordinate=\"global\" inertiafromgeom=\"true\"/>\n"
      "<default>\n"
      "<joint armature=\"1\" damping=\"1\" limited=\"true\"/>\n"
      "<geom conaffinity=\"1\" condim=\"1\" contype=\"1\" margin=\"0.001\" solimp=\"0.8 0.8 0.01\" "
      "solref=\"0.02 1\"/>\n"
      "<motor ctrllimited=\"true\" ctrlrange=\"-0.4 0.4\"/>\n"
      "</default>\n"
      "<option integrator=\"RK4\" timestep=\"0.002\"/>\n"
      "<worldbody>\n"
      "<geom name=\"floor\" type=\"plane\" pos=\"0 0 0\" size=\"20 20 0.125\" conaffinity=\"1\" "
      "condim=\"3\"/>\n"
      "<body name=\"torso\" pos=\"0 0 1.25\">\n";
  s += root_planar_joints("0 0 1.25", " ref=\"1.25\"");
  s += capsule_fromto("torso_geom", {0, 0, 1.45}, {0, 0, 1.05}, 0.05, " friction=\"0.9\"",
                      legacy_mass);
  s += planar_leg({"", -0.13, 0.26, 0.13, 0.06, 2.0}, legacy_mass);
  s += "</body>\n</worldbody>\n<actuator>\n";
  for (const char* j : {"thigh_joint", "leg_joint", "foot_joint"}) s += motor(j, 200);
  s += "</actuator>\n</mujoco>\n";
  return s;
}

/// Gym Walker2d (v2/v3): as Hopper's frame, two legs, left foot friction 1.9, gear 100.
inline std::string walker2d_mjcf(bool legacy_mass = false) {
  using namespace detail;
  std::string s =
      "<mujoco model=\"walker2d\">\n"
      "<compiler angle=\"degree\" coordinate=\"global\" inertiafromgeom=\"true\"/>\n"
      "<default>\n"
      "<joint armature=\"0.01\" damping=\"0.1\" limited=\"true\"/>\n"
      "<geom conaffinity=\"0\" condim=\"3\" contype=\"1\" density=\"1000\" friction=\"0.7 0.1 "
      "0.1\"/>\n"
      "</default>\n"
      "<option integrator=\"RK4\" timestep=\"0.002\"/>\n"
      "<worldbody>\n"
      "<geom name=\"floor\" type=\"plane\" pos=\"0 0 0\" size=\"40 40 40\" conaffinity=\"1\" "
      "condim=\"3\"/>\n"
      "<body name=\"torso\" pos=\"0 0 1.25\">\n";
  s += root_planar_joints("0 0 1.25", " ref=\"1.25\"");
  s += capsule_fromto("torso_geom", {0, 0, 1.45}, {0, 0, 1.05}, 0.05, " friction=\"0.9\"",
                      legacy_mass);
  s += planar_leg({"", 0.0, 0.2, 0.2, 0.06, 0.9}, legacy_mass);
  s += planar_leg({"_left", 0.0, 0.2, 0.2, 0.06, 1.9}, legacy_mass);
  s += "</body>\n</worldbody>\n<actuator>\n";
  for (const char* j : {"thigh_joint", "leg_joint", "foot_joint", "thigh_left_joint",
                        "leg_left_joint", "foot_left_joint"})
    s += motor(j, 100);
  s += "</actuator>\n</mujoco>\n";
  return s;
}

/// Gym HalfCheetah (v2/v3): local coordinates, radians, Euler, dt 0.01, total mass 14.
inline std::string half_cheetah_mjcf(bool legacy_mass = false) {
  using namespace detail;
  struct Segment {
    const char* name;
    const char* parent;  // informational: the nesting is fixed below
    V3 pos;
    double lo, hi, stiffness, damping;
    V3 geom_pos;
    double rot, half, gear;
  };
  static constexpr std::array<Segment, 6> kSeg{{
      {"bthigh", "torso", {-0.5, 0, 0}, -0.52, 1.05, 240, 6, {0.1, 0, -0.13}, -3.8, 0.145, 120},
      {"bshin",
       "bthigh",
       {0.16, 0, -0.25},
       -0.785,
       0.785,
       180,
       4.5,
       {-0.14, 0, -0.07},
       -2.03,
       0.15,
       90},
      {"bfoot",
       "bshin",
       {-0.28, 0, -0.14},
       -0.4,
       0.785,
       120,
       3,
       {0.03, 0, -0.097},
       -0.27,
       0.094,
       60},
      {"fthigh", "torso", {0.5, 0, 0}, -1, 0.7, 180, 4.5, {-0.07, 0, -0.12}, 0.52, 0.133, 120},
      {"fshin",
       "fthigh",
       {-0.14, 0, -0.24},
       -1.2,
       0.87,
       120,
       3,
       {0.065, 0, -0.09},
       -0.6,
       0.106,
       60},
      {"ffoot", "fshin", {0.13, 0, -0.18}, -0.5, 0.5, 60, 1.5, {0.045, 0, -0.07}, -0.6, 0.07, 30},
  }};
  constexpr double r = 0.046;
  std::string s =
      "<mujoco model=\"cheetah\">\n"
      "<compiler angle=\"radian\" coordinate=\"local\" inertiafromgeom=\"true\" "
      "settotalmass=\"14\"/>\n"
      "<default>\n"
      "<joint armature=\"0.1\" damping=\"0.01\" limited=\"true\" solimplimit=\"0 0.8 0.03\" "
      "solreflimit=\"0.02 1\" stiffness=\"8\"/>\n"
      "<geom conaffinity=\"0\" condim=\"3\" contype=\"1\" friction=\"0.4 0.1 0.1\" solimp=\"0 0.8 "
      "0.01\" solref=\"0.02 1\"/>\n"
      "<motor ctrllimited=\"true\" ctrlrange=\"-1 1\"/>\n"
      "</default>\n"
      "<option gravity=\"0 0 -9.81\" timestep=\"0.01\"/>\n"
      "<worldbody>\n"
      "<geom name=\"floor\" type=\"plane\" pos=\"0 0 0\" size=\"40 40 40\" conaffinity=\"1\" "
      "condim=\"3\"/>\n"
      "<body name=\"torso\" pos=\"0 0 0.7\">\n";
  s += root_planar_joints("0 0 0", "");
  s += capsule_fromto("torso", {-0.5, 0, 0}, {0.5, 0, 0}, r, "", legacy_mass);
  s += capsule_posrot("head", {0.6, 0, 0.1}, 0.87, r, 0.15, legacy_mass);
  // Two chains of three segments: back leg (0..2) and front leg (3..5).
  for (int chain = 0; chain < 2; ++chain) {
    for (int k = 0; k < 3; ++k) {
      const Segment& g = kSeg[static_cast<std::size_t>(3 * chain + k)];
      const std::string n = g.name;
      s += "<body name=\"" + n + "\" pos=\"" + vec(g.pos) + "\">\n";
      s += "<joint name=\"" + n + "\" type=\"hinge\" axis=\"0 1 0\" pos=\"0 0 0\" range=\"" +
           num(g.lo) + " " + num(g.hi) + "\" stiffness=\"" + num(g.stiffness) + "\" damping=\"" +
           num(g.damping) + "\"/>\n";
      s += capsule_posrot(n, g.geom_pos, g.rot, r, g.half, legacy_mass);
    }
    s += "</body>\n</body>\n</body>\n";
  }
  s += "</body>\n</worldbody>\n<actuator>\n";
  for (const auto& g : kSeg) s += motor(g.name, g.gear);
  s += "</actuator>\n</mujoco>\n";
  return s;
}

/// Gym Ant (v2/v3): local coordinates, degrees, RK4, dt 0.01, density 5, free torso.
inline std::string ant_mjcf(bool legacy_mass = false) {
  using namespace detail;
  struct Leg {
    const char* name;
    double dx, dy;
    const char* ankle_axis;
    double lo, hi;
  };
  static constexpr std::array<Leg, 4> kLeg{{
      {"front_left", 0.2, 0.2, "-1 1 0", 30, 70},
      {"front_right", -0.2, 0.2, "1 1 0", -70, -30},
      {"back", -0.2, -0.2, "-1 1 0", -70, -30},
      {"right_back", 0.2, -0.2, "1 1 0", 30, 70},
  }};
  constexpr double r = 0.08;
  std::string s =
      "<mujoco model=\"ant\">\n"
      "<compiler angle=\"degree\" coordinate=\"local\" inertiafromgeom=\"true\"/>\n"
      "<option integrator=\"RK4\" timestep=\"0.01\"/>\n"
      "<default>\n"
      "<joint armature=\"1\" damping=\"1\" limited=\"true\"/>\n"
      "<geom conaffinity=\"0\" condim=\"3\" density=\"5.0\" friction=\"1 0.5 0.5\" "
      "margin=\"0.01\"/>\n"
      "</default>\n"
      "<worldbody>\n"
      "<geom name=\"floor\" type=\"plane\" pos=\"0 0 0\" size=\"40 40 40\" conaffinity=\"1\" "
      "condim=\"3\"/>\n"
      "<body name=\"torso\" pos=\"0 0 0.75\">\n"
      "<geom name=\"torso_geom\" type=\"sphere\" pos=\"0 0 0\" size=\"0.25\"/>\n"
      "<joint name=\"root\" type=\"free\" pos=\"0 0 0\" armature=\"0\" damping=\"0\" "
      "limited=\"false\" margin=\"0.01\"/>\n";
  for (std::size_t i = 0; i < kLeg.size(); ++i) {
    const Leg& l = kLeg[i];
    const std::string id = std::to_string(i + 1);
    const V3 d{l.dx, l.dy, 0.0}, d2{2 * l.dx, 2 * l.dy, 0.0}, o{0, 0, 0};
    s += "<body name=\"" + std::string(l.name) + "_leg\" pos=\"0 0 0\">\n";
    s += capsule_fromto("aux_" + id + "_geom", o, d, r, "", legacy_mass);
    s += "<body name=\"aux_" + id + "\" pos=\"" + vec(d) + "\">\n";
    s += "<joint name=\"hip_" + id +
         "\" type=\"hinge\" axis=\"0 0 1\" pos=\"0 0 0\" range=\"-30 30\"/>\n";
    s += capsule_fromto(std::string(l.name) + "_upper_geom", o, d, r, "", legacy_mass);
    s += "<body name=\"" + std::string(l.name) + "_foot\" pos=\"" + vec(d) + "\">\n";
    s += "<joint name=\"ankle_" + id + "\" type=\"hinge\" axis=\"" + l.ankle_axis +
         "\" pos=\"0 0 0\" range=\"" + num(l.lo) + " " + num(l.hi) + "\"/>\n";
    s += capsule_fromto(std::string(l.name) + "_ankle_geom", o, d2, r, "", legacy_mass);
    s += "</body>\n</body>\n</body>\n";
  }
  s += "</body>\n</worldbody>\n<actuator>\n";
  for (int i : {4, 1, 2, 3}) {
    s += motor("hip_" + std::to_string(i), 150);
    s += motor("ankle_" + std::to_string(i), 150);
  }
  s += "</actuator>\n</mujoco>\n";
  return s;
}

}  // namespace synthrl::mujoco
