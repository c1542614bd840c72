#include "dome/datasets/mesostructure.h"

#include "dome/datasets/error.h"
#include "dome/datasets/json_keys.h"
#include "dome/datasets/noise.h"

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <algorithm>
#include <cmath>

using nlohmann::json;

namespace dome {
namespace {

double smoothstep(double a, double b, double x) {
  double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Leather: Worley cells whose borders are grooves; plateaus carry fine noise.
struct LeatherPoint {
  double groove;  // 0 on plateaus, 1 at the bottom of a groove
  double fine;    // fine-scale relief in [-1, 1]
  uint32_t cell;
};
// The fine relief only shapes the height; the SVBRDF skips it (`withFine` false).
LeatherPoint leatherAt(const MesoMaterial& m, const Eigen::Vector3d& p, bool withFine = true) {
  double cell = m.leatherCell * m.scale;
  WorleyDistances w = worleyNoise(p / cell, m.seed);
  double border = w.f2 - w.f1;  // 0 on the border between two cells
  double fine = withFine ? fractalNoise(p / (0.3 * cell), 3, m.seed + 17) : 0.0;
  return {1.0 - smoothstep(0.0, 0.35, border), fine, w.cellId};
}

// Fabric: plain weave; warp threads run along u, weft along v, alternating over and under.
struct WeavePoint {
  double height;  // in units of the thread height, [0, 1]
  bool warpOnTop;
  double profile;  // cross-section of the top thread, 0 at its edge, 1 on its crown
};
WeavePoint weaveAt(const MesoMaterial& m, const Eigen::Vector3d& p, Eigen::Vector3d& uAxis) {
  Eigen::Vector3d n = m.weaveNormal.normalized();
  uAxis = (m.fibreDirection - m.fibreDirection.dot(n) * n).normalized();
  Eigen::Vector3d vAxis = n.cross(uAxis);
  double period = m.fabricPeriod * m.scale;
  double u = p.dot(uAxis) / period, v = p.dot(vAxis) / period;
  double fu = u - std::floor(u) - 0.5, fv = v - std::floor(v) - 0.5;
  int i = int(std::floor(u)), j = int(std::floor(v));
  auto crossSection = [](double f) { return std::sqrt(std::max(0.0, 1.0 - std::pow(2.0 * f / 0.92, 2.0))); };
  // Each thread undulates by half a cell: up where it crosses over, down where it passes under.
  double warpLift = 0.5 + 0.5 * std::cos(M_PI * (u - 0.5 + double(j)));
  double weftLift = 0.5 - 0.5 * std::cos(M_PI * (v - 0.5 + double(i)));
  double warp = crossSection(fv) * (0.45 + 0.55 * warpLift);
  double weft = crossSection(fu) * (0.45 + 0.55 * weftLift);
  if (warp >= weft) return {warp, true, crossSection(fv)};
  return {weft, false, crossSection(fu)};
}

// Wood: growth rings around the log's axis, disturbed by noise; pores are
// pits elongated along the grain.
struct WoodPoint {
  double late;  // 0 in early wood, 1 in late wood
  double pore;  // 0 outside pores, 1 at their bottom
};
WoodPoint woodAt(const MesoMaterial& m, const Eigen::Vector3d& p) {
  Eigen::Vector3d axis = m.logAxis.normalized();
  Eigen::Vector3d q = p - m.logCentre;
  Eigen::Vector3d radial = q - q.dot(axis) * axis;
  double spacing = m.ringSpacing * m.scale;
  double r = radial.norm() + 0.35 * spacing * fractalNoise(p / (6 * spacing), 3, m.seed + 5);
  double phase = r / spacing - std::floor(r / spacing);
  double late = smoothstep(0.55, 0.75, phase) * (1.0 - smoothstep(0.92, 1.0, phase));
  // Pores: stretch coordinates along the grain so cells become elongated pits.
  Eigen::Vector3d other = std::abs(axis.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  Eigen::Vector3d b1 = axis.cross(other).normalized(), b2 = axis.cross(b1);
  double size = m.poreSize * m.scale;
  Eigen::Vector3d stretched(q.dot(axis) / (4 * size), q.dot(b1) / size, q.dot(b2) / size);
  WorleyDistances w = worleyNoise(stretched, m.seed + 11);
  // Early wood has larger and more pores (ring-porous wood such as oak).
  double keep = hashToUnit(w.cellId) < (0.75 - 0.5 * late) ? 1.0 : 0.0;
  double pore = keep * (1.0 - smoothstep(0.12, 0.3, w.f1));
  return {late, pore};
}

}  // namespace

double MesoMaterial::height(const Eigen::Vector3d& p) const {
  if (heightScale == 0.0) return 0.0;
  switch (kind) {
    case Kind::Plain:
      return 0.0;
    case Kind::Leather: {
      LeatherPoint l = leatherAt(*this, p);
      // Plateaus sit at +0.3 groove depths, grooves go down to -0.7: about zero mean.
      return heightScale * leatherGroove * (0.3 - l.groove + 0.08 * l.fine);
    }
    case Kind::Fabric: {
      Eigen::Vector3d u;
      return heightScale * fabricHeight * (weaveAt(*this, p, u).height - 0.5);
    }
    case Kind::Wood: {
      WoodPoint w = woodAt(*this, p);
      return heightScale * (ringRelief * (0.5 - w.late) - poreDepth * w.pore);
    }
  }
  return 0.0;
}

double MesoMaterial::maxHeight() const {
  switch (kind) {
    case Kind::Plain: return 0.0;
    case Kind::Leather: return std::abs(heightScale) * leatherGroove * 0.8;
    case Kind::Fabric: return std::abs(heightScale) * fabricHeight * 0.5;
    case Kind::Wood: return std::abs(heightScale) * (0.5 * ringRelief + poreDepth);
  }
  return 0.0;
}

double MesoMaterial::featureSize() const {
  switch (kind) {
    case Kind::Plain: return 1.0;
    case Kind::Leather: return 0.25 * leatherCell * scale;
    case Kind::Fabric: return 0.25 * fabricPeriod * scale;
    case Kind::Wood: return poreSize * scale;
  }
  return 1.0;
}

Eigen::Vector2d MesoMaterial::surfaceUv(const Eigen::Vector3d& p) const {
  Eigen::Vector3d n = weaveNormal.normalized();
  Eigen::Vector3d u = (fibreDirection - fibreDirection.dot(n) * n).normalized();
  return {p.dot(u), p.dot(n.cross(u))};
}

SvbrdfSample MesoMaterial::svbrdf(const Eigen::Vector3d& p) const {
  SvbrdfSample s;
  switch (kind) {
    case Kind::Plain:
      s.albedo = plainAlbedo;
      s.specular = plainSpecular;
      s.alphaU = s.alphaV = plainAlpha;
      break;
    case Kind::Leather: {
      LeatherPoint l = leatherAt(*this, p, false);
      double variation = 0.85 + 0.3 * hashToUnit(l.cell) + 0.1 * fractalNoise(p / (4 * leatherCell * scale), 2, seed + 3);
      s.albedo = leatherColour * variation * (1.0 - 0.45 * l.groove);
      s.specular = 0.045;
      s.alphaU = s.alphaV = leatherAlphaTop + (leatherAlphaGroove - leatherAlphaTop) * l.groove;
      break;
    }
    case Kind::Fabric: {
      Eigen::Vector3d uAxis;
      WeavePoint w = weaveAt(*this, p, uAxis);
      s.albedo = (w.warpOnTop ? warpColour : weftColour) * (0.55 + 0.45 * w.profile);
      s.specular = fabricSpecular;
      // Fibres are smooth along their length: warp threads run along u, weft threads along v.
      s.alphaU = w.warpOnTop ? fabricAlphaAlong : fabricAlphaAcross;
      s.alphaV = w.warpOnTop ? fabricAlphaAcross : fabricAlphaAlong;
      break;
    }
    case Kind::Wood: {
      WoodPoint w = woodAt(*this, p);
      s.albedo = earlyColour + (lateColour - earlyColour) * w.late;
      s.albedo *= 1.0 - 0.5 * w.pore;
      s.specular = woodSpecular;
      s.alphaU = s.alphaV = woodAlpha + 0.3 * w.pore;
      break;
    }
  }
  return s;
}

std::string kindName(MesoMaterial::Kind kind) {
  switch (kind) {
    case MesoMaterial::Kind::Plain: return "plain";
    case MesoMaterial::Kind::Leather: return "leather";
    case MesoMaterial::Kind::Fabric: return "fabric";
    case MesoMaterial::Kind::Wood: return "wood";
  }
  return "plain";
}

MesoMaterial::Kind kindFromName(const std::string& name) {
  if (name == "plain") return MesoMaterial::Kind::Plain;
  if (name == "leather") return MesoMaterial::Kind::Leather;
  if (name == "fabric") return MesoMaterial::Kind::Fabric;
  if (name == "wood") return MesoMaterial::Kind::Wood;
  throw InputError("unknown material '" + name + "' (plain, leather, fabric or wood)");
}

MesoMaterial makeMesoMaterial(const std::string& name) {
  MesoMaterial m;
  m.kind = kindFromName(name);
  return m;
}

namespace {
json v3(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

// Every parameter, by name, for reading and writing alike.
template <class Visit>
void visitParameters(MesoMaterial& m, Visit&& visit) {
  visit("seed", m.seed);
  visit("scale", m.scale);
  visit("height_scale", m.heightScale);
  visit("plain_albedo", m.plainAlbedo);
  visit("plain_specular", m.plainSpecular);
  visit("plain_alpha", m.plainAlpha);
  visit("leather_cell", m.leatherCell);
  visit("leather_groove", m.leatherGroove);
  visit("leather_colour", m.leatherColour);
  visit("leather_alpha_top", m.leatherAlphaTop);
  visit("leather_alpha_groove", m.leatherAlphaGroove);
  visit("fabric_period", m.fabricPeriod);
  visit("fabric_height", m.fabricHeight);
  visit("warp_colour", m.warpColour);
  visit("weft_colour", m.weftColour);
  visit("fibre_direction", m.fibreDirection);
  visit("weave_normal", m.weaveNormal);
  visit("fabric_alpha_along", m.fabricAlphaAlong);
  visit("fabric_alpha_across", m.fabricAlphaAcross);
  visit("fabric_specular", m.fabricSpecular);
  visit("ring_spacing", m.ringSpacing);
  visit("pore_size", m.poreSize);
  visit("pore_depth", m.poreDepth);
  visit("ring_relief", m.ringRelief);
  visit("early_colour", m.earlyColour);
  visit("late_colour", m.lateColour);
  visit("log_axis", m.logAxis);
  visit("log_centre", m.logCentre);
  visit("wood_alpha", m.woodAlpha);
  visit("wood_specular", m.woodSpecular);
}
}  // namespace

json jsonFromMesoMaterial(const MesoMaterial& material) {
  json j;
  j["kind"] = kindName(material.kind);
  MesoMaterial copy = material;
  visitParameters(copy, [&](const char* key, auto& value) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, Eigen::Vector3d>)
      j[key] = v3(value);
    else
      j[key] = value;
  });
  return j;
}

MesoMaterial mesoMaterialFromJson(const json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where + ": material must be a JSON object");
  MesoMaterial m;
  // Every parameter's key, "kind", and the note writeGroundTruth adds; a
  // misspelt parameter would otherwise keep its default without a word.
  std::vector<std::string> known = {"kind", "svbrdf_evaluated_at"};
  visitParameters(m, [&](const char* key, auto&) { known.push_back(key); });
  requireKnownKeys(j, known, where);
  if (!j.contains("kind") || !j["kind"].is_string()) throw InputError(where + ": key 'kind': missing or not a string");
  try {
    m.kind = kindFromName(j["kind"].get<std::string>());
  } catch (const InputError& e) {
    throw InputError(where + ": key 'kind': " + e.what());
  }
  visitParameters(m, [&](const char* key, auto& value) {
    auto it = j.find(key);
    if (it == j.end()) return;
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      if (!it->is_array() || it->size() != 3 || !(*it)[0].is_number() || !(*it)[1].is_number() || !(*it)[2].is_number())
        throw InputError(where + ": key '" + key + "': expected an array of 3 numbers");
      value = Eigen::Vector3d((*it)[0].get<double>(), (*it)[1].get<double>(), (*it)[2].get<double>());
    } else if constexpr (std::is_same_v<T, uint32_t>) {
      if (!it->is_number_unsigned()) throw InputError(where + ": key '" + key + "': expected a non-negative integer");
      value = it->get<uint32_t>();
    } else {
      if (!it->is_number()) throw InputError(where + ": key '" + key + "': expected a number");
      value = it->get<double>();
    }
  });
  return m;
}

}  // namespace dome
