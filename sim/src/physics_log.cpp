// The contact engine's state as Foxglove scene updates and pivot.SimState messages, and as debug
// markers.
#include "pivot/sim/physics_log.hpp"

#include <cmath>

#include "foxglove/SceneUpdate.pb.h"
#include "pivot/SimState.pb.h"
#include "pivot/foxglove_convert.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/render.hpp"

namespace pivot::sim {

namespace {

void vec(foxglove::Vector3* v, const Eigen::Vector3d& x) {
  v->set_x(x.x()), v->set_y(x.y()), v->set_z(x.z());
}

// A geometry as a cube, cylinder, sphere or triangle list at its world pose.
void add_geometry(foxglove::SceneEntity* e, const Geometry& g, const Eigen::Isometry3d& X_WG,
                  double r, double gr, double b, double a) {
  if (g.shape.type == ShapeType::kSphere) {
    auto* s = e->add_spheres();
    set_pose(s->mutable_pose(), X_WG);
    vec(s->mutable_size(), Eigen::Vector3d::Constant(2 * g.shape.radius));
    set_colour(s->mutable_color(), r, gr, b, a);
    return;
  }
  if (g.size.squaredNorm() > 0 && g.shape.hull.vertices.size() == 8) {
    auto* c = e->add_cubes();
    set_pose(c->mutable_pose(), X_WG);
    vec(c->mutable_size(), g.size);
    set_colour(c->mutable_color(), r, gr, b, a);
    return;
  }
  if (g.size.squaredNorm() > 0 && g.size.x() == g.size.y()) {
    auto* c = e->add_cylinders();
    set_pose(c->mutable_pose(), X_WG);
    vec(c->mutable_size(), g.size);
    c->set_bottom_scale(1), c->set_top_scale(1);
    set_colour(c->mutable_color(), r, gr, b, a);
    return;
  }
  auto* t = e->add_triangles();
  set_pose(t->mutable_pose(), X_WG);
  set_colour(t->mutable_color(), r, gr, b, a);
  for (const auto& f : g.shape.hull.faces) {
    for (std::size_t k = 1; k + 1 < f.loop.size(); ++k) {
      for (int v : {f.loop[0], f.loop[k], f.loop[k + 1]}) {
        auto* p = t->add_points();
        const Eigen::Vector3d& x = g.shape.hull.vertices[v];
        p->set_x(x.x()), p->set_y(x.y()), p->set_z(x.z());
      }
    }
  }
}

// An arrow from p along v (Foxglove arrows point along their pose's x axis).
void add_arrow(foxglove::SceneEntity* e, const Eigen::Vector3d& p, const Eigen::Vector3d& v,
               double r, double g, double b) {
  const double len = v.norm();
  if (!(len > 1e-6)) return;
  auto* a = e->add_arrows();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = p;
  X.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), v).toRotationMatrix();
  set_pose(a->mutable_pose(), X);
  const double head = std::min(0.01, 0.4 * len);
  a->set_shaft_length(len - head), a->set_shaft_diameter(0.002), a->set_head_length(head),
      a->set_head_diameter(0.005);
  set_colour(a->mutable_color(), r, g, b, 1.0);
}

Eigen::Isometry3d geometry_pose(const PhysicsData& d, const Geometry& g) {
  return g.body < 0 ? g.X_BG : d.X_WB[g.body] * g.X_BG;
}

}  // namespace

Status log_physics_state(logs::Recorder& recorder, const PhysicsModel& model,
                         const PhysicsData& data, bool include_static, std::uint64_t t0_ns,
                         double newtons_per_metre) {
  const std::uint64_t t = t0_ns + static_cast<std::uint64_t>(std::llround(data.time * 1e9));
  foxglove::SceneUpdate u;
  for (const Geometry& g : model.geometries()) {
    if (g.body < 0 && !include_static) continue;
    auto* e = add_entity(u, "geometry/" + g.name, t);
    if (g.body < 0)
      add_geometry(e, g, g.X_BG, 0.70, 0.58, 0.44, 0.5);
    else if (g.material == Material::kFinger)
      add_geometry(e, g, geometry_pose(data, g), 0.2, 0.2, 0.25, 1.0);
    else
      add_geometry(e, g, geometry_pose(data, g), 0.85, 0.20, 0.15, 0.9);
  }
  auto* contacts = add_entity(u, "contacts", t);
  for (const Contact& c : data.contacts) {
    auto* s = contacts->add_spheres();
    set_pose(s->mutable_pose(), Eigen::Isometry3d(Eigen::Translation3d(c.p_W)));
    vec(s->mutable_size(), Eigen::Vector3d::Constant(0.003));
    set_colour(s->mutable_color(), 0.1, 0.1, 0.1, 1.0);
    add_arrow(contacts, c.p_W, c.force_W() / newtons_per_metre, 0.9, 0.6, 0.0);
  }
  if (model.fingertip() >= 0) {
    auto* cmd = add_entity(u, "command", t);
    const Eigen::Vector3d p = data.X_WB[model.fingertip()].translation();
    add_arrow(cmd, p, data.applied_wrench_W.head<3>() / newtons_per_metre, 0.9, 0.1, 0.1);
    const int nv = data.command.n_velocity;
    for (int k = 0; k < nv; ++k) {
      const Eigen::Vector3d dir = data.command.T.row(k).head<3>().transpose();
      if (dir.norm() > 0.5 && std::abs(data.command.eta[k]) > 0)
        add_arrow(cmd, p, dir * (0.03 * (data.command.eta[k] > 0 ? 1 : -1)), 0.1, 0.8, 0.1);
    }
  }
  PIVOT_RETURN_IF_ERROR(recorder.write("/sim/world", u, t));

  pivot::SimState s;
  set_timestamp(s.mutable_timestamp(), t);
  s.set_time(data.time);
  for (std::size_t b = 0; b < model.bodies().size(); ++b) {
    auto* bs = s.add_bodies();
    bs->set_name(model.bodies()[b].name);
    set_pose(bs->mutable_pose(), data.X_WO(model, static_cast<int>(b)));
    vec(bs->mutable_linear_velocity(), data.V_WB[b].head<3>());
    vec(bs->mutable_angular_velocity(), data.V_WB[b].tail<3>());
  }
  for (const Contact& c : data.contacts) {
    auto* cs = s.add_contacts();
    cs->set_a(model.geometries()[c.geometry_a].name);
    cs->set_b(model.geometries()[c.geometry_b].name);
    vec(cs->mutable_position(), c.p_W);
    vec(cs->mutable_normal(), c.n_W);
    cs->set_gap(c.gap);
    cs->set_friction(c.mu);
    vec(cs->mutable_force(), c.force_W());
  }
  if (model.fingertip() >= 0) {
    s.set_n_velocity(data.command.n_velocity);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) s.add_command_basis(data.command.T(i, j));
    for (int i = 0; i < 6; ++i) {
      s.add_command_magnitudes(data.command.eta[i]);
      s.add_applied_wrench(data.applied_wrench_W[i]);
      s.add_external_wrench(data.external_wrench_fingertip_W[i]);
    }
  }
  for (Eigen::Index i = 0; i < data.q.size(); ++i) s.add_joint_positions(data.q[i]);
  for (Eigen::Index i = 0; i < data.tau.size(); ++i) s.add_joint_torques(data.tau[i]);
  s.set_solver_steps(data.diagnostics.solver_steps);
  s.set_unconverged_steps(data.diagnostics.unconverged_steps);
  s.set_ik_failures(data.diagnostics.ik_failures);
  s.set_max_penetration(data.diagnostics.max_penetration);
  return recorder.write("/sim/state", s, t);
}

void add_physics_markers(const PhysicsModel& model, const PhysicsData& data, MarkerList& markers,
                         double newtons_per_metre) {
  for (const Contact& c : data.contacts) {
    markers.add_point(c.p_W, {0.05f, 0.05f, 0.05f, 1.0f}, 6.0f);
    const Eigen::Vector3d f = c.force_W() / newtons_per_metre;
    if (f.norm() > 1e-4)
      markers.add_arrow(c.p_W, f, {0.95f, 0.6f, 0.0f, 1.0f}, {0.0015, 0.004, 0.008});
  }
  const int tip = model.fingertip();
  if (tip < 0) return;
  const Eigen::Vector3d p = data.X_WB[tip].translation();
  markers.add_sphere(p, model.fingertip_spec().radius, {0.2f, 0.2f, 0.25f, 1.0f});
  const Eigen::Vector3d w = data.applied_wrench_W.head<3>() / newtons_per_metre;
  if (w.norm() > 1e-4) markers.add_arrow(p, w, {0.9f, 0.1f, 0.1f, 1.0f}, {0.0015, 0.004, 0.008});
  for (int k = 0; k < data.command.n_velocity; ++k) {
    const Eigen::Vector3d dir = data.command.T.row(k).head<3>().transpose();
    if (dir.norm() > 0.5 && std::abs(data.command.eta[k]) > 0)
      markers.add_arrow(p, dir * (data.command.eta[k] > 0 ? 0.03 : -0.03), {0.1f, 0.8f, 0.1f, 1.0f},
                        {0.0015, 0.004, 0.008});
  }
}

Status render_physics_image(const PhysicsModel& model, const PhysicsData& data,
                            const Camera& camera, RgbaImage& image) {
  std::vector<Body> bodies;
  for (const Geometry& g : model.geometries()) {
    Body b;
    b.name = g.name;
    b.label = g.label;
    b.X_WB = geometry_pose(data, g);
    if (g.shape.type == ShapeType::kSphere) {
      b.mesh = make_capsule_mesh(g.shape.radius, 0.0, 16);
    } else {
      for (const auto& v : g.shape.hull.vertices) b.mesh.vertices.push_back(v.cast<float>());
      for (const auto& f : g.shape.hull.faces)
        for (std::size_t k = 1; k + 1 < f.loop.size(); ++k)
          b.mesh.triangles.emplace_back(f.loop[0], f.loop[k], f.loop[k + 1]);
    }
    b.rgba = g.body < 0                        ? std::array<float, 4>{0.70f, 0.58f, 0.44f, 1.0f}
             : g.material == Material::kFinger ? std::array<float, 4>{0.2f, 0.2f, 0.25f, 1.0f}
                                               : std::array<float, 4>{0.85f, 0.20f, 0.15f, 1.0f};
    bodies.push_back(std::move(b));
  }
  MarkerList markers;
  add_physics_markers(model, data, markers);
  Status st;
  std::unique_ptr<Renderer> renderer =
      Renderer::create(camera.intrinsics.width, camera.intrinsics.height, st);
  PIVOT_RETURN_IF_ERROR(st);
  return renderer->render(camera, bodies, markers, image);
}

}  // namespace pivot::sim
