// Convex hulls and contact manifolds: separating axes over face normals and edge pairs, then
// clipping of the incident face against the reference face (face contacts) or closest points of
// two edges (edge contacts). Everything runs in A's frame and is mapped to the world at the end.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "pivot/sim/contact.hpp"

namespace pivot::sim {

namespace {

using Eigen::Vector3d;

// Edges from the face loops (each once) and their distinct directions; centre and radius.
void finish_hull(ConvexHull& h) {
  h.edges.clear(), h.edge_directions.clear();
  for (const auto& f : h.faces) {
    for (std::size_t k = 0; k < f.loop.size(); ++k) {
      int a = f.loop[k], b = f.loop[(k + 1) % f.loop.size()];
      if (a > b) std::swap(a, b);
      if (std::find(h.edges.begin(), h.edges.end(), std::make_pair(a, b)) == h.edges.end())
        h.edges.emplace_back(a, b);
    }
  }
  for (const auto& [a, b] : h.edges) {
    const Vector3d d = (h.vertices[b] - h.vertices[a]).normalized();
    bool seen = false;
    for (const auto& e : h.edge_directions) seen = seen || std::abs(e.dot(d)) > 1.0 - 1e-9;
    if (!seen) h.edge_directions.push_back(d);
  }
  h.centre.setZero();
  for (const auto& v : h.vertices) h.centre += v;
  h.centre /= static_cast<double>(h.vertices.size());
  h.bounding_radius = 0.0;
  for (const auto& v : h.vertices) h.bounding_radius = std::max(h.bounding_radius, v.norm());
}

ConvexHull::Face face_from_loop(const std::vector<Vector3d>& v, std::vector<int> loop) {
  ConvexHull::Face f;
  Vector3d n = Vector3d::Zero();
  for (std::size_t k = 0; k < loop.size(); ++k)  // Newell's normal of the loop
    n += v[loop[k]].cross(v[loop[(k + 1) % loop.size()]]);
  f.normal = n.normalized();
  f.offset = f.normal.dot(v[loop[0]]);
  f.loop = std::move(loop);
  return f;
}

}  // namespace

ConvexHull make_box_hull(const Vector3d& size) {
  ConvexHull h;
  for (int i = 0; i < 8; ++i)
    h.vertices.emplace_back((i & 1 ? 0.5 : -0.5) * size.x(), (i & 2 ? 0.5 : -0.5) * size.y(),
                            (i & 4 ? 0.5 : -0.5) * size.z());
  for (int k = 0; k < 3; ++k) {
    const int u = (k + 1) % 3, w = (k + 2) % 3;  // u x w = k
    const auto index = [&](int sk, int su, int sw) { return (sk << k) | (su << u) | (sw << w); };
    h.faces.push_back(face_from_loop(
        h.vertices, {index(1, 0, 0), index(1, 1, 0), index(1, 1, 1), index(1, 0, 1)}));
    h.faces.push_back(face_from_loop(
        h.vertices, {index(0, 0, 1), index(0, 1, 1), index(0, 1, 0), index(0, 0, 0)}));
  }
  finish_hull(h);
  h.is_box = true;
  h.half_extents = size / 2;
  return h;
}

ConvexHull make_cylinder_hull(double radius, double height, int segments) {
  ConvexHull h;
  const int n = std::max(segments, 3);
  for (int s = 0; s < 2; ++s) {
    for (int i = 0; i < n; ++i) {
      const double a = 2.0 * std::numbers::pi * i / n;
      h.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a),
                              (s ? 0.5 : -0.5) * height);
    }
  }
  std::vector<int> top, bottom;
  for (int i = 0; i < n; ++i) top.push_back(n + i), bottom.push_back(n - 1 - i);
  h.faces.push_back(face_from_loop(h.vertices, top));
  h.faces.push_back(face_from_loop(h.vertices, bottom));
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    h.faces.push_back(face_from_loop(h.vertices, {i, j, n + j, n + i}));
  }
  finish_hull(h);
  return h;
}

Status make_hull_from_mesh(const TriangleMesh& mesh, ConvexHull& out, double tolerance) {
  out = ConvexHull{};
  // Weld coincident vertices so faces share indices.
  std::vector<int> remap(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Vector3d v = mesh.vertices[i].cast<double>();
    if (!v.allFinite()) return Status::error("mesh vertex " + std::to_string(i) + " is not finite");
    int found = -1;
    for (std::size_t k = 0; k < out.vertices.size() && found < 0; ++k)
      if ((out.vertices[k] - v).norm() <= tolerance) found = static_cast<int>(k);
    if (found < 0) found = static_cast<int>(out.vertices.size()), out.vertices.push_back(v);
    remap[i] = found;
  }
  if (out.vertices.size() < 4)
    return Status::error("mesh has " + std::to_string(out.vertices.size()) +
                         " distinct vertices; a convex body needs at least 4");
  // Group triangles by plane.
  struct Plane {
    Vector3d n;
    double d;
    std::vector<int> verts;
  };
  std::vector<Plane> planes;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || static_cast<std::size_t>(t[k]) >= mesh.vertices.size())
        return Status::error("mesh triangle refers to vertex " + std::to_string(t[k]) + " of " +
                             std::to_string(mesh.vertices.size()));
    const Vector3d a = out.vertices[remap[t[0]]], b = out.vertices[remap[t[1]]],
                   c = out.vertices[remap[t[2]]];
    const Vector3d cr = (b - a).cross(c - a);
    if (cr.norm() < 1e-12) continue;
    const Vector3d n = cr.normalized();
    const double d = n.dot(a);
    Plane* p = nullptr;
    for (auto& q : planes)
      if (q.n.dot(n) > 1.0 - 1e-9 && std::abs(q.d - d) <= tolerance) p = &q;
    if (!p) planes.push_back({n, d, {}}), p = &planes.back();
    for (int k = 0; k < 3; ++k)
      if (std::find(p->verts.begin(), p->verts.end(), remap[t[k]]) == p->verts.end())
        p->verts.push_back(remap[t[k]]);
  }
  if (planes.size() < 4) return Status::error("mesh is flat or degenerate: fewer than 4 faces");
  for (const auto& p : planes) {
    for (std::size_t i = 0; i < out.vertices.size(); ++i) {
      if (p.n.dot(out.vertices[i]) - p.d > tolerance)
        return Status::error("mesh is not convex: vertex " + std::to_string(i) + " lies " +
                             std::to_string(p.n.dot(out.vertices[i]) - p.d) +
                             " m outside a face plane");
    }
    // Order the face's vertices counter-clockwise about its normal.
    Vector3d c = Vector3d::Zero();
    for (int v : p.verts) c += out.vertices[v];
    c /= static_cast<double>(p.verts.size());
    const Vector3d u = (out.vertices[p.verts[0]] - c).normalized(), w = p.n.cross(u);
    std::vector<std::pair<double, int>> by_angle;
    for (int v : p.verts) {
      const Vector3d r = out.vertices[v] - c;
      by_angle.emplace_back(std::atan2(r.dot(w), r.dot(u)), v);
    }
    std::sort(by_angle.begin(), by_angle.end());
    ConvexHull::Face f;
    f.normal = p.n, f.offset = p.d;
    for (const auto& [angle, v] : by_angle) f.loop.push_back(v);
    out.faces.push_back(std::move(f));
  }
  finish_hull(out);
  return Status::ok();
}

// --- contact manifolds ---------------------------------------------------------------------------

namespace {

// Scratch reused across calls: no allocation once the largest shapes have been seen.
struct Scratch {
  std::vector<Vector3d> vb;  // B's vertices in A's frame
  std::vector<Vector3d> poly, next;
  std::vector<ContactPoint> found;
};
thread_local Scratch scratch;

// Supports along direction n: min and max of n·v.
void project(const std::vector<Vector3d>& v, const Vector3d& n, double& lo, double& hi) {
  lo = hi = n.dot(v[0]);
  for (std::size_t i = 1; i < v.size(); ++i) {
    const double s = n.dot(v[i]);
    lo = std::min(lo, s), hi = std::max(hi, s);
  }
}

// The same for a hull whose axes are R's columns and whose origin is at t (in the frame of n):
// boxes in closed form (centre ± Σ|n·axis| half-extent), others by their vertices.
void project(const ConvexHull& h, const std::vector<Vector3d>& v, const Eigen::Matrix3d& R,
             const Vector3d& t, const Vector3d& n, double& lo, double& hi) {
  if (!h.is_box) return project(v, n, lo, hi);
  const Vector3d local = R.transpose() * n;
  const double c = n.dot(t), r = local.cwiseAbs().dot(h.half_extents);
  lo = c - r, hi = c + r;
}

// Keeps the part of `poly` with s·x <= d (Sutherland-Hodgman against one plane).
void clip(std::vector<Vector3d>& poly, std::vector<Vector3d>& next, const Vector3d& s, double d) {
  next.clear();
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const Vector3d& p = poly[k];
    const Vector3d& q = poly[(k + 1) % poly.size()];
    const double dp = s.dot(p) - d, dq = s.dot(q) - d;
    if (dp <= 0) next.push_back(p);
    if ((dp < 0 && dq > 0) || (dp > 0 && dq < 0)) next.push_back(p + (q - p) * (dp / (dp - dq)));
  }
  poly.swap(next);
}

// At most 4 of the points: the deepest, the farthest from it, then the two spanning the largest
// triangles on either side of that segment.
void reduce_to_four(std::vector<ContactPoint>& pts, const Vector3d& n) {
  if (pts.size() <= 4) return;
  const auto pick = [&](auto score) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < pts.size(); ++i)
      if (score(pts[i]) > score(pts[best])) best = i;
    return best;
  };
  std::array<ContactPoint, 4> keep;
  std::size_t i = pick([](const ContactPoint& c) { return -c.gap; });
  keep[0] = pts[i];
  i = pick([&](const ContactPoint& c) { return (c.p_W - keep[0].p_W).squaredNorm(); });
  keep[1] = pts[i];
  const Vector3d e = keep[1].p_W - keep[0].p_W;
  const auto side = [&](const ContactPoint& c) { return e.cross(c.p_W - keep[0].p_W).dot(n); };
  keep[2] = pts[pick(side)];
  keep[3] = pts[pick([&](const ContactPoint& c) { return -side(c); })];
  pts.assign(keep.begin(), keep.end());
}

// Closest points of segments p0-p1 and q0-q1.
void closest_segments(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0,
                      const Vector3d& q1, Vector3d& cp, Vector3d& cq) {
  const Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r), c = d1.dot(r),
               b = d1.dot(d2), den = a * e - b * b;
  double s = den > 1e-18 ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0) t = 0, s = std::clamp(-c / a, 0.0, 1.0);
  if (t > 1) t = 1, s = std::clamp((b - c) / a, 0.0, 1.0);
  cp = p0 + d1 * s, cq = q0 + d2 * t;
}

// Sphere centre c (in the hull's frame) against the hull: closest surface point q, outward
// normal n at it and the signed distance of c from the surface.
void sphere_hull_local(const ConvexHull& h, const Vector3d& c, Vector3d& q, Vector3d& n,
                       double& dist) {
  double s_max = -1e300;
  int f_max = 0;
  for (std::size_t f = 0; f < h.faces.size(); ++f) {
    const double s = h.faces[f].normal.dot(c) - h.faces[f].offset;
    if (s > s_max) s_max = s, f_max = static_cast<int>(f);
  }
  if (s_max <= 0) {  // inside: leave through the nearest face
    n = h.faces[f_max].normal, q = c - n * s_max, dist = s_max;
    return;
  }
  dist = 1e300;
  q = c;
  for (const auto& face : h.faces) {
    const double s = face.normal.dot(c) - face.offset;
    if (s <= 0) continue;
    const Vector3d proj = c - face.normal * s;
    bool inside = true;
    for (std::size_t k = 0; k < face.loop.size() && inside; ++k) {
      const Vector3d& a = h.vertices[face.loop[k]];
      const Vector3d& b = h.vertices[face.loop[(k + 1) % face.loop.size()]];
      inside = (b - a).cross(proj - a).dot(face.normal) >= 0;
    }
    if (inside) {
      if (s < dist) dist = s, q = proj;
      continue;
    }
    for (std::size_t k = 0; k < face.loop.size(); ++k) {
      const Vector3d& a = h.vertices[face.loop[k]];
      const Vector3d& b = h.vertices[face.loop[(k + 1) % face.loop.size()]];
      const double t = std::clamp((c - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      const Vector3d p = a + (b - a) * t;
      const double d = (c - p).norm();
      if (d < dist) dist = d, q = p;
    }
  }
  n = (c - q) / dist;
}

int sphere_hull(double r, const Eigen::Isometry3d& X_WS, const ConvexHull& h,
                const Eigen::Isometry3d& X_WH, bool sphere_is_a, double margin,
                std::vector<ContactPoint>& out) {
  const Vector3d c = X_WH.inverse() * X_WS.translation();
  Vector3d q = Vector3d::Zero(), n = Vector3d::UnitZ();
  double dist = 0.0;
  sphere_hull_local(h, c, q, n, dist);
  const double gap = dist - r;
  if (gap >= margin) return 0;
  ContactPoint cp;
  const Vector3d n_W = X_WH.linear() * n;
  cp.p_W = X_WH * q + n_W * (gap / 2);
  cp.n_W = sphere_is_a ? Vector3d(-n_W) : n_W;  // from A towards B
  cp.gap = gap;
  cp.feature = 0;
  out.push_back(cp);
  return 1;
}

int hull_hull(const ConvexHull& A, const Eigen::Isometry3d& X_WA, const ConvexHull& B,
              const Eigen::Isometry3d& X_WB, double margin, std::vector<ContactPoint>& out) {
  const Eigen::Isometry3d X_AB = X_WA.inverse() * X_WB;
  const Eigen::Matrix3d R_AB = X_AB.linear();
  auto& vb = scratch.vb;
  const auto transform_b = [&] {
    vb.resize(B.vertices.size());
    for (std::size_t i = 0; i < vb.size(); ++i) vb[i] = X_AB * B.vertices[i];
  };
  if (!B.is_box) transform_b();  // boxes are projected in closed form until the clipping
  const Vector3d cA = A.centre, cB = X_AB * B.centre;
  const Eigen::Matrix3d I3 = Eigen::Matrix3d::Identity();
  const Vector3d t_AB = X_AB.translation();

  // Face axes of A, then of B.
  double best_a = -1e300, best_b = -1e300, lo, hi;
  int face_a = -1, face_b = -1;
  for (std::size_t f = 0; f < A.faces.size(); ++f) {
    project(B, vb, R_AB, t_AB, A.faces[f].normal, lo, hi);
    const double s = lo - A.faces[f].offset;
    if (s >= margin) return 0;
    if (s > best_a) best_a = s, face_a = static_cast<int>(f);
  }
  for (std::size_t f = 0; f < B.faces.size(); ++f) {
    const Vector3d m = R_AB * B.faces[f].normal;
    const double d = B.faces[f].offset + m.dot(X_AB.translation());
    project(A, A.vertices, I3, Vector3d::Zero(), m, lo, hi);
    const double s = lo - d;
    if (s >= margin) return 0;
    if (s > best_b) best_b = s, face_b = static_cast<int>(f);
  }
  if (face_a < 0 || face_b < 0) return 0;  // no finite separation along any face axis
  // Edge pairs.
  double best_e = -1e300;
  Vector3d axis_e = Vector3d::Zero();
  int ea = -1, eb = -1;
  for (std::size_t i = 0; i < A.edge_directions.size(); ++i) {
    for (std::size_t j = 0; j < B.edge_directions.size(); ++j) {
      Vector3d ax = A.edge_directions[i].cross(R_AB * B.edge_directions[j]);
      const double len = ax.norm();
      if (len < 1e-6) continue;
      ax /= len;
      if (ax.dot(cB - cA) < 0) ax = -ax;
      double alo, ahi, blo, bhi;
      project(A, A.vertices, I3, Vector3d::Zero(), ax, alo, ahi);
      project(B, vb, R_AB, t_AB, ax, blo, bhi);
      const double s = blo - ahi;
      if (s >= margin) return 0;
      if (s > best_e) best_e = s, axis_e = ax, ea = static_cast<int>(i), eb = static_cast<int>(j);
    }
  }
  const double best_face = std::max(best_a, best_b);
  const std::size_t first = out.size();
  if (B.is_box) transform_b();

  if (ea >= 0 && best_e > best_face + 1e-4) {
    // Edge contact: the supporting edges of A (max along the axis) and of B (min along it).
    const auto support_edge = [&](const ConvexHull& h, const std::vector<Vector3d>& v,
                                  const Vector3d& dir, double sign) {
      int best = -1;
      double best_s = -1e300;
      for (std::size_t k = 0; k < h.edges.size(); ++k) {
        const Vector3d d = (v[h.edges[k].second] - v[h.edges[k].first]).normalized();
        if (std::abs(d.dot(dir)) < 1.0 - 1e-6) continue;
        const double s = sign * axis_e.dot(v[h.edges[k].first] + v[h.edges[k].second]);
        if (s > best_s) best_s = s, best = static_cast<int>(k);
      }
      return best;
    };
    const int ka = support_edge(A, A.vertices, A.edge_directions[ea], 1.0);
    const int kb = support_edge(B, vb, R_AB * B.edge_directions[eb], -1.0);
    if (ka < 0 || kb < 0) return 0;
    Vector3d pa, pb;
    closest_segments(A.vertices[A.edges[ka].first], A.vertices[A.edges[ka].second],
                     vb[B.edges[kb].first], vb[B.edges[kb].second], pa, pb);
    ContactPoint cp;
    cp.gap = (pb - pa).dot(axis_e);
    if (cp.gap >= margin) return 0;
    cp.p_W = X_WA * ((pa + pb) / 2);
    cp.n_W = X_WA.linear() * axis_e;
    cp.feature =
        0x40000000u | (static_cast<std::uint32_t>(ka) << 12) | static_cast<std::uint32_t>(kb);
    out.push_back(cp);
    return 1;
  }

  // Face contact: clip the incident face against the reference face's side planes.
  const bool ref_is_a = best_a >= best_b - 1e-9;
  Vector3d n;  // reference normal, outward from the reference body
  double d;
  const std::vector<Vector3d>* ref_v;
  const std::vector<int>* ref_loop;
  const ConvexHull* inc;
  const std::vector<Vector3d>* inc_v;
  int ref_face;
  if (ref_is_a) {
    n = A.faces[face_a].normal, d = A.faces[face_a].offset;
    ref_v = &A.vertices, ref_loop = &A.faces[face_a].loop, inc = &B, inc_v = &vb;
    ref_face = face_a;
  } else {
    n = R_AB * B.faces[face_b].normal;
    d = B.faces[face_b].offset + n.dot(X_AB.translation());
    ref_v = &vb, ref_loop = &B.faces[face_b].loop, inc = &A, inc_v = &A.vertices;
    ref_face = face_b;
  }
  int inc_face = 0;
  double most_anti = 1e300;
  for (std::size_t f = 0; f < inc->faces.size(); ++f) {
    const Vector3d m = ref_is_a ? Vector3d(R_AB * inc->faces[f].normal) : inc->faces[f].normal;
    const double c = m.dot(n);
    if (c < most_anti) most_anti = c, inc_face = static_cast<int>(f);
  }
  auto& poly = scratch.poly;
  poly.clear();
  for (int v : inc->faces[inc_face].loop) poly.push_back((*inc_v)[v]);
  for (std::size_t k = 0; k < ref_loop->size() && !poly.empty(); ++k) {
    const Vector3d& p = (*ref_v)[(*ref_loop)[k]];
    const Vector3d& q = (*ref_v)[(*ref_loop)[(k + 1) % ref_loop->size()]];
    const Vector3d s = (q - p).cross(n).normalized();
    clip(poly, scratch.next, s, s.dot(p));
  }
  auto& found = scratch.found;
  found.clear();
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const double gap = n.dot(poly[k]) - d;
    if (gap >= margin) continue;
    ContactPoint cp;
    cp.gap = gap;
    cp.p_W = poly[k] - n * (gap / 2);  // A's frame for now
    cp.feature = (ref_is_a ? 0u : 0x80000000u) | (static_cast<std::uint32_t>(ref_face) << 16) |
                 (static_cast<std::uint32_t>(inc_face) << 8) | static_cast<std::uint32_t>(k);
    found.push_back(cp);
  }
  reduce_to_four(found, n);
  const Vector3d n_W = X_WA.linear() * (ref_is_a ? n : Vector3d(-n));
  for (auto& cp : found) {
    cp.p_W = X_WA * cp.p_W;
    cp.n_W = n_W;
    out.push_back(cp);
  }
  return static_cast<int>(out.size() - first);
}

}  // namespace

int collide(const Shape& a, const Eigen::Isometry3d& X_WA, const Shape& b,
            const Eigen::Isometry3d& X_WB, double margin, std::vector<ContactPoint>& out) {
  // A non-finite pose or margin has no contacts (NaN separations would pick no reference face).
  if (!X_WA.matrix().allFinite() || !X_WB.matrix().allFinite() || !std::isfinite(margin)) return 0;
  // Bounding-sphere rejection (hull origins may be off-centre: radii are about the origin).
  if ((X_WA.translation() - X_WB.translation()).norm() >
      a.bounding_radius() + b.bounding_radius() + margin)
    return 0;
  if (a.type == ShapeType::kHull && b.type == ShapeType::kHull)
    return hull_hull(a.hull, X_WA, b.hull, X_WB, margin, out);
  if (a.type == ShapeType::kSphere && b.type == ShapeType::kHull)
    return sphere_hull(a.radius, X_WA, b.hull, X_WB, true, margin, out);
  if (a.type == ShapeType::kHull && b.type == ShapeType::kSphere)
    return sphere_hull(b.radius, X_WB, a.hull, X_WA, false, margin, out);
  return 0;
}

}  // namespace pivot::sim
