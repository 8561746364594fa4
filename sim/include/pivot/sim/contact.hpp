// Contact geometry of the physics engine: convex shapes in their own frames, and contact manifolds
// (points, normals, signed gaps) between two placed shapes. Metres; poses X_WA map shape
// coordinates to world coordinates.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "pivot/sim/shapes.hpp"

namespace pivot::sim {

// A convex polyhedron in its own frame: vertices, faces with outward unit normals and the plane
// offset (normal · x = offset on the face), each face's vertex loop counter-clockwise about its
// normal, and the distinct edge directions used by the separating-axis test. Copyable, movable.
struct ConvexHull {
  struct Face {
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    double offset = 0.0;
    std::vector<int> loop;
  };
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Face> faces;
  std::vector<std::pair<int, int>> edges;            // vertex index pairs, each edge once
  std::vector<Eigen::Vector3d> edge_directions;      // unit, one per parallel class
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // mean of the vertices
  // Boxes from make_box_hull: the separating-axis test projects them in closed form.
  bool is_box = false;
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
  double bounding_radius = 0.0;  // of the vertices about the origin
};

// A box of full side lengths `size` centred at the origin.
[[nodiscard]] ConvexHull make_box_hull(const Eigen::Vector3d& size);
// A prism of `segments` sides approximating a cylinder about z, centred at the origin. The
// polygon's vertices lie on the circle of `radius`.
[[nodiscard]] ConvexHull make_cylinder_hull(double radius, double height, int segments);
// The hull of a convex triangle mesh: coplanar triangles are merged into one face. Errors: fewer
// than 4 vertices, a degenerate (flat) mesh, non-finite vertices, or a mesh that is not convex
// (a vertex more than `tolerance` outside a face plane).
Status make_hull_from_mesh(const TriangleMesh& mesh, ConvexHull& out, double tolerance = 1e-6);

// What a contact point touches: a shape of the engine, placed in the world.
enum class ShapeType : std::uint8_t { kHull, kSphere };
struct Shape {
  ShapeType type = ShapeType::kHull;
  ConvexHull hull;      // kHull
  double radius = 0.0;  // kSphere, metres
  [[nodiscard]] double bounding_radius() const {
    return type == ShapeType::kSphere ? radius : hull.bounding_radius;
  }
};

// One contact point between shapes A and B: the world position halfway between the two
// surfaces, the unit normal pointing from A towards B (B is pushed along +normal), and the signed
// gap along it (negative: penetration). `feature` identifies the touching features so that the
// same point can be recognised from one step to the next.
struct ContactPoint {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();
  double gap = 0.0;
  std::uint32_t feature = 0;
};

// Appends to `out` the contact manifold of A at X_WA and B at X_WB: every point whose gap is below
// `margin`, at most 4 per pair for face contacts (the points spanning the largest area, deepest
// first), 2 for an edge resting on a face, 1 for an edge crossing an edge or a sphere. Returns the
// number of points added. Sphere-sphere is not supported (returns 0); nor are non-finite poses or
// margins (0: a bad state has no contacts; the physics step refuses such a state itself).
int collide(const Shape& a, const Eigen::Isometry3d& X_WA, const Shape& b,
            const Eigen::Isometry3d& X_WB, double margin, std::vector<ContactPoint>& out);

}  // namespace pivot::sim
