#include "dome/render/microfacet.h"

#include "dome/render/sampling.h"

#include <algorithm>
#include <cmath>

namespace dome::render {

float GgxDistribution::D(const Vec3& wm) const {
  if (wm.z() <= 0) return 0.f;
  float x = wm.x() / alphaX, y = wm.y() / alphaY, z = wm.z();
  float s = x * x + y * y + z * z;
  return 1 / (kPi * alphaX * alphaY * s * s);
}

float GgxDistribution::lambda(const Vec3& w) const {
  float z2 = w.z() * w.z();
  if (z2 == 0) return std::numeric_limits<float>::infinity();
  float a2 = (alphaX * alphaX * w.x() * w.x() + alphaY * alphaY * w.y() * w.y()) / z2;
  return (std::sqrt(1 + a2) - 1) / 2;
}

float GgxDistribution::visibleD(const Vec3& w, const Vec3& wm) const {
  if (w.z() <= 0) return 0.f;
  return G1(w) / w.z() * D(wm) * std::max(0.f, w.dot(wm));
}

Vec3 GgxDistribution::sampleVisibleNormal(const Vec3& w, const Vec2& u) const {
  // Heitz 2018: stretch to the hemisphere configuration, sample the projected
  // half disk, unstretch.
  Vec3 vh = Vec3(alphaX * w.x(), alphaY * w.y(), w.z()).normalized();
  float lensq = vh.x() * vh.x() + vh.y() * vh.y();
  Vec3 t1 = lensq > 0 ? Vec3(-vh.y(), vh.x(), 0) / std::sqrt(lensq) : Vec3(1, 0, 0);
  Vec3 t2 = vh.cross(t1);
  float r = std::sqrt(u.x());
  float phi = 2 * kPi * u.y();
  float p1 = r * std::cos(phi), p2 = r * std::sin(phi);
  float s = 0.5f * (1 + vh.z());
  p2 = (1 - s) * std::sqrt(std::max(0.f, 1 - p1 * p1)) + s * p2;
  Vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.f, 1 - p1 * p1 - p2 * p2)) * vh;
  return Vec3(alphaX * nh.x(), alphaY * nh.y(), std::max(1e-6f, nh.z())).normalized();
}

float fresnelConductor(float cosTheta, float eta, float k) {
  float c = std::clamp(cosTheta, 0.f, 1.f);
  float cos2 = c * c, sin2 = 1 - cos2;
  float eta2 = eta * eta, k2 = k * k;
  float t0 = eta2 - k2 - sin2;
  float a2b2 = std::sqrt(std::max(0.f, t0 * t0 + 4 * eta2 * k2));
  float t1 = a2b2 + cos2;
  float a = std::sqrt(std::max(0.f, 0.5f * (a2b2 + t0)));
  float t2 = 2 * c * a;
  float rs = (t1 - t2) / (t1 + t2);
  float t3 = cos2 * a2b2 + sin2 * sin2;
  float t4 = t2 * sin2;
  float rp = rs * (t3 - t4) / (t3 + t4);
  return 0.5f * (rp + rs);
}

float fresnelDielectric(float cosTheta, float eta) {
  float ci = std::clamp(cosTheta, 0.f, 1.f);
  float sin2t = (1 - ci * ci) / (eta * eta);
  if (sin2t >= 1) return 1.f;
  float ct = std::sqrt(1 - sin2t);
  float rpar = (eta * ci - ct) / (eta * ci + ct);
  float rperp = (ci - eta * ct) / (ci + eta * ct);
  return 0.5f * (rpar * rpar + rperp * rperp);
}

Vec3 reflect(const Vec3& w, const Vec3& n) { return 2 * w.dot(n) * n - w; }

}  // namespace dome::render
