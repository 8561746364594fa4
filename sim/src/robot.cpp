#include "pivot/sim/robot.hpp"

#include <console_bridge/console.h>
#include <sys/stat.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <string_view>

namespace pivot::sim {

namespace {

// Always-on invariant: a caller broke a precondition (wrong sizes), so stop with a message.
void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "pivot::sim robot: %s\n", what);
  std::abort();
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// ---------------------------------------------------------------------------------------------
// Parsing

// Collects what urdfdom reports through console_bridge while it parses, instead of printing it.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages.push_back(text);
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) errors.push_back(text);
  }
  std::vector<std::string> messages, errors;
};

// TinyXML steps over a multi-byte UTF-8 character by its lead byte alone, so a truncated sequence
// at the end of the text makes it read past the buffer (found by fuzz_urdf): the text must be
// well-formed UTF-8 without NUL bytes before TinyXML sees it.
Status check_utf8(const std::string& xml) {
  for (std::size_t i = 0; i < xml.size();) {
    const auto c = static_cast<unsigned char>(xml[i]);
    const std::size_t n = c < 0x80                ? 1
                          : c >= 0xc2 && c < 0xe0 ? 2
                          : c >= 0xe0 && c < 0xf0 ? 3
                          : c >= 0xf0 && c < 0xf5 ? 4
                                                  : 0;
    bool ok = c != 0 && n > 0 && i + n <= xml.size();
    for (std::size_t k = 1; ok && k < n; ++k)
      ok = (static_cast<unsigned char>(xml[i + k]) & 0xc0) == 0x80;
    if (!ok) return Status::error("the URDF is not UTF-8 text (byte " + std::to_string(i) + ")");
    i += n;
  }
  return Status::ok();
}

// TinyXML parses nested elements recursively: refuse nesting deeper than this before it does.
constexpr int kMaxXmlDepth = 256;

// The deepest element nesting in `xml`, counted over tags (comments, declarations and CDATA
// skipped); stops counting past kMaxXmlDepth and reports the line where it got there.
Status check_xml_depth(const std::string& xml) {
  int depth = 0, line = 1;
  for (std::size_t i = 0; i < xml.size(); ++i) {
    if (xml[i] == '\n') ++line;
    if (xml[i] != '<') continue;
    auto skip_to = [&](const char* end) {
      const std::size_t stop = xml.find(end, i);
      const std::size_t to = stop == std::string::npos ? xml.size() : stop;
      line += static_cast<int>(std::count(xml.begin() + static_cast<std::ptrdiff_t>(i),
                                          xml.begin() + static_cast<std::ptrdiff_t>(to), '\n'));
      i = to;
    };
    if (xml.compare(i, 4, "<!--") == 0) {
      skip_to("-->");
    } else if (xml.compare(i, 9, "<![CDATA[") == 0) {
      skip_to("]]>");
    } else if (xml.compare(i, 2, "<?") == 0 || xml.compare(i, 2, "<!") == 0) {
      skip_to(">");
    } else if (xml.compare(i, 2, "</") == 0) {
      --depth;
      skip_to(">");
    } else {
      const std::size_t start = i;
      skip_to(">");
      const bool empty = i < xml.size() && i > start && xml[i - 1] == '/';
      if (!empty && ++depth > kMaxXmlDepth) {
        return Status::error("XML nests more than " + std::to_string(kMaxXmlDepth) +
                             " elements deep at line " + std::to_string(line));
      }
    }
  }
  return Status::ok();
}

// urdfdom keeps the links of a model whose joints form a cycle alive forever (they hold each other
// by shared_ptr), and pivot's chain walk would go round it: cycles are found here first, from the
// XML, in one pass over the joints (each link's parent chain is walked once).
Status check_joint_cycles(const TiXmlDocument& doc) {
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (!robot) return Status::ok();  // urdfdom says what is missing
  std::map<std::string, std::pair<std::string, std::string>> parent_of;  // child: parent, joint
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j;
       j = j->NextSiblingElement("joint")) {
    const TiXmlElement* p = j->FirstChildElement("parent");
    const TiXmlElement* c = j->FirstChildElement("child");
    const char* parent = p ? p->Attribute("link") : nullptr;
    const char* child = c ? c->Attribute("link") : nullptr;
    const char* name = j->Attribute("name");
    if (!parent || !child) continue;  // urdfdom says what is missing
    const std::string joint = name ? name : "";
    if (std::string_view(parent) == child)
      return Status::error("joint " + quoted(joint) + " has link " + quoted(child) +
                           " as both parent and child");
    const auto [it, fresh] = parent_of.emplace(child, std::make_pair(parent, joint));
    if (!fresh)
      return Status::error("link " + quoted(child) + " is the child of two joints, " +
                           quoted(it->second.second) + " and " + quoted(joint));
  }
  std::map<std::string, int> state;  // 1: on the walk now, 2: known to reach a root
  for (const auto& [start, unused] : parent_of) {
    std::vector<std::string> walk;
    std::string link = start;
    while (true) {
      int& s = state[link];
      if (s == 2) break;
      if (s == 1) {
        return Status::error("the joints form a cycle (through joint " +
                             quoted(parent_of.at(link).second) + ", child link " + quoted(link) +
                             ")");
      }
      s = 1;
      walk.push_back(link);
      const auto up = parent_of.find(link);
      if (up == parent_of.end()) break;
      link = up->second.first;
    }
    for (const std::string& l : walk) state[l] = 2;
  }
  return Status::ok();
}

// XML syntax first (TinyXML knows the line and column), then urdfdom with its reasons captured.
Status parse_urdf(const std::string& xml, urdf::ModelInterfaceSharedPtr& out) {
  PIVOT_RETURN_IF_ERROR(check_utf8(xml));
  PIVOT_RETURN_IF_ERROR(check_xml_depth(xml));
  TiXmlDocument doc;
  doc.Parse(xml.c_str(), nullptr, TIXML_ENCODING_UTF8);
  if (doc.Error()) {
    return Status::error("malformed XML at line " + std::to_string(doc.ErrorRow()) + ", column " +
                         std::to_string(doc.ErrorCol()) + ": " + doc.ErrorDesc());
  }
  PIVOT_RETURN_IF_ERROR(check_joint_cycles(doc));
  // console_bridge's handler is process-wide: one parse at a time; the handler outlives every swap.
  static std::mutex mutex;
  static CaptureHandler capture;
  std::lock_guard<std::mutex> lock(mutex);
  capture.messages.clear();
  capture.errors.clear();
  console_bridge::useOutputHandler(&capture);
  out = urdf::parseURDF(xml);
  console_bridge::restorePreviousOutputHandler();
  // urdfdom drops some elements it cannot parse (a collision whose radius is "nan") with only an
  // error in its log: any error it logs fails the load.
  if (out && capture.errors.empty()) return Status::ok();
  out.reset();
  std::string why;
  for (const auto& m : capture.errors.empty() ? capture.messages : capture.errors)
    why += (why.empty() ? "" : "; ") + m;
  return Status::error("urdfdom rejected the model: " + (why.empty() ? "no reason given" : why));
}

// A URDF pose as an isometry, or an error naming `what` if a number is not finite.
Status to_isometry(const urdf::Pose& pose, const std::string& what, Eigen::Isometry3d& X) {
  const auto& p = pose.position;
  const auto& r = pose.rotation;
  Eigen::Quaterniond quat(r.w, r.x, r.y, r.z);
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) ||
      !quat.coeffs().allFinite() || quat.norm() < 0.5) {
    return Status::error(what + ": origin has a non-finite number");
  }
  X = Eigen::Isometry3d::Identity();
  X.linear() = quat.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.x, p.y, p.z);
  return Status::ok();
}

std::string joint_type_name(int type) {
  switch (type) {
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    default:
      return "of unknown type";
  }
}

// The joint's type, axis and limits, checked.
Status convert_joint(const urdf::Joint& uj, RobotJoint& j) {
  const std::string where = "joint " + quoted(uj.name);
  j.name = uj.name;
  switch (uj.type) {
    case urdf::Joint::REVOLUTE:
      j.type = JointType::kRevolute;
      break;
    case urdf::Joint::CONTINUOUS:
      j.type = JointType::kContinuous;
      break;
    case urdf::Joint::PRISMATIC:
      j.type = JointType::kPrismatic;
      break;
    case urdf::Joint::FIXED:
      j.type = JointType::kFixed;
      break;
    default:
      return Status::error(where + " (parent " + quoted(uj.parent_link_name) + ", child " +
                           quoted(uj.child_link_name) + ") is " + joint_type_name(uj.type) +
                           "; only revolute, continuous, prismatic and fixed joints are supported");
  }
  if (uj.mimic) {
    return Status::error(where + " mimics joint " + quoted(uj.mimic->joint_name) +
                         "; mimic joints are not supported");
  }
  PIVOT_RETURN_IF_ERROR(to_isometry(uj.parent_to_joint_origin_transform, where, j.X_PJ));
  if (j.type == JointType::kFixed) return Status::ok();

  // Axis: finite and non-zero, stored as a unit vector.
  const Eigen::Vector3d axis(uj.axis.x, uj.axis.y, uj.axis.z);
  if (!axis.allFinite() || axis.norm() < 1e-9) {
    return Status::error(where + ": axis must be a finite, non-zero vector");
  }
  j.axis_J = axis.normalized();

  // Limits: required for revolute and prismatic joints, optional (velocity, effort) for continuous.
  const auto& lim = uj.limits;
  if (!lim) {
    if (j.type == JointType::kContinuous) return Status::ok();
    return Status::error(where + ": has no <limit>");
  }
  if (!std::isfinite(lim->lower) || !std::isfinite(lim->upper) || !std::isfinite(lim->velocity) ||
      !std::isfinite(lim->effort)) {
    return Status::error(where + ": a limit is not a finite number");
  }
  if (lim->velocity < 0 || lim->effort < 0) {
    return Status::error(where + ": velocity and effort limits must not be negative");
  }
  j.limits.velocity = lim->velocity;
  j.limits.effort = lim->effort;
  if (j.type == JointType::kContinuous) return Status::ok();
  if (lim->lower > lim->upper) {
    return Status::error(where + ": lower limit " + std::to_string(lim->lower) +
                         " is above upper limit " + std::to_string(lim->upper));
  }
  j.limits.lower = lim->lower;
  j.limits.upper = lim->upper;
  return Status::ok();
}

std::string link_names(const urdf::ModelInterface& urdf) {
  std::string names;
  int count = 0;
  for (const auto& [name, link] : urdf.links_) {
    if (++count > 30) return names + ", ...";
    names += (names.empty() ? "" : ", ") + name;
  }
  return names;
}

// The links from base to tip, or an error if either is unknown or the tip is not below the base.
Status find_chain(const urdf::ModelInterface& urdf, const std::string& base, const std::string& tip,
                  std::vector<urdf::LinkConstSharedPtr>& chain) {
  if (!urdf.getLink(base)) {
    return Status::error("unknown base link " + quoted(base) + " (links: " + link_names(urdf) +
                         ")");
  }
  urdf::LinkConstSharedPtr link = urdf.getLink(tip);
  if (!link) {
    return Status::error("unknown tip link " + quoted(tip) + " (links: " + link_names(urdf) + ")");
  }
  chain.clear();
  // A chain longer than the model has links goes round a cycle of joints: name a joint on it.
  for (; link; link = link->getParent()) {
    if (chain.size() > urdf.links_.size()) {
      const std::string joint = link->parent_joint ? link->parent_joint->name : "?";
      return Status::error("the joints form a cycle (through joint " + quoted(joint) +
                           ", child link " + quoted(link->name) + ")");
    }
    chain.push_back(link);
    if (link->name == base) break;
  }
  if (chain.back()->name != base) {
    return Status::error("tip link " + quoted(tip) + " is not below base link " + quoted(base));
  }
  std::reverse(chain.begin(), chain.end());
  return Status::ok();
}

// Appends link `ul` with `uj` (may be null for the base) joining it to links[parent].
Status add_link(const urdf::Link& ul, const urdf::Joint* uj, int parent, RobotModel& m) {
  RobotLink link;
  link.name = ul.name;
  if (uj) {
    RobotJoint j;
    PIVOT_RETURN_IF_ERROR(convert_joint(*uj, j));
    j.parent_link = parent;
    j.child_link = static_cast<int>(m.links.size());
    link.parent_joint = static_cast<int>(m.joints.size());
    m.joints.push_back(std::move(j));
  }
  m.links.push_back(std::move(link));
  return Status::ok();
}

// Links hanging from the chain by fixed joints (recursively) move with it: append them.
Status add_attached_links(std::vector<urdf::LinkConstSharedPtr>& ulinks, RobotModel& m) {
  std::set<std::string> present;
  for (const auto& l : ulinks) present.insert(l->name);
  for (std::size_t i = 0; i < ulinks.size(); ++i) {
    for (const auto& uj : ulinks[i]->child_joints) {
      if (uj->type != urdf::Joint::FIXED || present.count(uj->child_link_name)) continue;
      urdf::LinkConstSharedPtr child;
      for (const auto& c : ulinks[i]->child_links) {
        if (c->name == uj->child_link_name) child = c;
      }
      if (!child) continue;
      PIVOT_RETURN_IF_ERROR(add_link(*child, uj.get(), static_cast<int>(i), m));
      ulinks.push_back(child);
      present.insert(child->name);
    }
  }
  return Status::ok();
}

// ---------------------------------------------------------------------------------------------
// Collision shapes

std::string resolve_mesh_path(const std::string& filename, const std::string& mesh_dir) {
  std::string path = filename;
  if (path.rfind("file://", 0) == 0) path = path.substr(7);
  if (!path.empty() && path[0] != '/') path = mesh_dir + "/" + path;
  return path;
}

// One URDF collision element as a CollisionShape.
Status convert_shape(const urdf::Collision& c, const std::string& where,
                     const std::string& mesh_dir, CollisionShape& s) {
  PIVOT_RETURN_IF_ERROR(to_isometry(c.origin, where, s.X_LS));
  if (!c.geometry) return Status::error(where + ": has no geometry");
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  switch (c.geometry->type) {
    case urdf::Geometry::BOX: {
      const auto& d = static_cast<const urdf::Box&>(*c.geometry).dim;
      s.kind = ShapeKind::kBox;
      s.box_size = Eigen::Vector3d(d.x, d.y, d.z);
      if (!positive(d.x) || !positive(d.y) || !positive(d.z)) {
        return Status::error(where + ": box sizes must be positive and finite");
      }
      return Status::ok();
    }
    case urdf::Geometry::SPHERE:
      s.kind = ShapeKind::kSphere;
      s.radius = static_cast<const urdf::Sphere&>(*c.geometry).radius;
      if (!positive(s.radius)) return Status::error(where + ": sphere radius must be positive");
      return Status::ok();
    case urdf::Geometry::CYLINDER: {
      const auto& cyl = static_cast<const urdf::Cylinder&>(*c.geometry);
      s.kind = ShapeKind::kCapsule;  // the documented convention: cylinders are capsules
      s.radius = cyl.radius;
      s.length = cyl.length;
      if (!positive(s.radius) || !std::isfinite(s.length) || s.length < 0) {
        return Status::error(where + ": cylinder radius must be positive, length not negative");
      }
      return Status::ok();
    }
    case urdf::Geometry::MESH: {
      const auto& mesh = static_cast<const urdf::Mesh&>(*c.geometry);
      s.kind = ShapeKind::kMesh;
      if (mesh.filename.rfind("package://", 0) == 0) {
        return Status::error(where + ": mesh " + quoted(mesh.filename) +
                             " uses package://, which pivot does not resolve; give a path relative "
                             "to the URDF");
      }
      PIVOT_RETURN_IF_ERROR(
          load_mesh(resolve_mesh_path(mesh.filename, mesh_dir), s.mesh).with_context(where));
      const Eigen::Vector3f scale(static_cast<float>(mesh.scale.x),
                                  static_cast<float>(mesh.scale.y),
                                  static_cast<float>(mesh.scale.z));
      if (!scale.allFinite()) return Status::error(where + ": mesh scale is not finite");
      for (auto& v : s.mesh.vertices) v = v.cwiseProduct(scale);
      return Status::ok();
    }
  }
  return Status::error(where + ": unknown geometry type");
}

// The shape as triangles in its own frame.
TriangleMesh shape_mesh(const CollisionShape& s) {
  switch (s.kind) {
    case ShapeKind::kBox:
      return make_box_mesh(s.box_size);
    case ShapeKind::kSphere:
      return make_capsule_mesh(s.radius, 0.0);
    case ShapeKind::kCapsule:
      return make_capsule_mesh(s.radius, s.length);
    case ShapeKind::kMesh:
      return s.mesh;
  }
  return {};
}

// Appends `part` placed by X_LS to `mesh`, leaving out zero-area triangles (capsule poles).
void append_mesh(const TriangleMesh& part, const Eigen::Isometry3d& X_LS, TriangleMesh& mesh) {
  const int offset = static_cast<int>(mesh.vertices.size());
  const Eigen::Isometry3f X = X_LS.cast<float>();
  for (const auto& v : part.vertices) mesh.vertices.push_back(X * v);
  for (const auto& t : part.triangles) {
    const auto& a = part.vertices[t[0]];
    const auto& b = part.vertices[t[1]];
    const auto& c = part.vertices[t[2]];
    if ((b - a).cross(c - a).squaredNorm() > 0) mesh.triangles.push_back(t.array() + offset);
  }
}

Status read_collisions(const urdf::Link& ul, const std::string& mesh_dir, RobotLink& link) {
  for (std::size_t k = 0; k < ul.collision_array.size(); ++k) {
    const std::string where = "link " + quoted(ul.name) + " collision " + std::to_string(k);
    CollisionShape s;
    PIVOT_RETURN_IF_ERROR(convert_shape(*ul.collision_array[k], where, mesh_dir, s));
    append_mesh(shape_mesh(s), s.X_LS, link.collision_mesh);
    link.collisions.push_back(std::move(s));
  }
  return Status::ok();
}

// q indices and limit vectors from the chain's movable joints.
void index_coordinates(RobotModel& m) {
  m.nq = 0;
  m.joint_of_q.clear();
  for (int k = 0; k + 1 < m.num_chain_links; ++k) {
    RobotJoint& j = m.joints[k];
    if (j.type == JointType::kFixed) continue;
    j.q_index = m.nq++;
    m.joint_of_q.push_back(k);
  }
  m.q_lower.resize(m.nq);
  m.q_upper.resize(m.nq);
  for (int i = 0; i < m.nq; ++i) {
    m.q_lower[i] = m.joints[m.joint_of_q[i]].limits.lower;
    m.q_upper[i] = m.joints[m.joint_of_q[i]].limits.upper;
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Loading

int RobotModel::link_index(std::string_view link_name) const {
  for (std::size_t i = 0; i < links.size(); ++i) {
    if (links[i].name == link_name) return static_cast<int>(i);
  }
  return -1;
}

int RobotModel::joint_index(std::string_view joint_name) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == joint_name) return static_cast<int>(i);
  }
  return -1;
}

Status load_robot_model_from_string(const std::string& urdf_xml, const std::string& base_link,
                                    const std::string& tip_link, RobotModel& out,
                                    const std::string& mesh_dir) {
  urdf::ModelInterfaceSharedPtr urdf;
  PIVOT_RETURN_IF_ERROR(parse_urdf(urdf_xml, urdf));
  std::vector<urdf::LinkConstSharedPtr> ulinks;
  PIVOT_RETURN_IF_ERROR(find_chain(*urdf, base_link, tip_link, ulinks));

  // The chain, base to tip, then the links fixed to it.
  RobotModel m;
  m.name = urdf->getName();
  for (std::size_t i = 0; i < ulinks.size(); ++i) {
    const urdf::Joint* uj = i == 0 ? nullptr : ulinks[i]->parent_joint.get();
    PIVOT_RETURN_IF_ERROR(add_link(*ulinks[i], uj, static_cast<int>(i) - 1, m));
  }
  m.num_chain_links = static_cast<int>(ulinks.size());
  m.tip_link = m.num_chain_links - 1;
  PIVOT_RETURN_IF_ERROR(add_attached_links(ulinks, m));
  for (std::size_t i = 0; i < ulinks.size(); ++i) {
    PIVOT_RETURN_IF_ERROR(read_collisions(*ulinks[i], mesh_dir, m.links[i]));
  }
  index_coordinates(m);
  out = std::move(m);
  return Status::ok();
}

Status load_robot_model(const std::string& urdf_path, const std::string& base_link,
                        const std::string& tip_link, RobotModel& out) {
  // Only regular files of sensible size: a device file would be read until memory runs out.
  constexpr off_t kMaxUrdfBytes = 1 << 24;
  struct stat st {};
  if (::stat(urdf_path.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode))
      return Status::error("URDF file " + quoted(urdf_path) + " is not a regular file");
    if (st.st_size > kMaxUrdfBytes)
      return Status::error("URDF file " + quoted(urdf_path) + " is larger than " +
                           std::to_string(kMaxUrdfBytes) + " bytes");
  }
  std::ifstream in(urdf_path, std::ios::binary);
  if (!in) return Status::error("cannot open URDF file " + quoted(urdf_path));
  std::ostringstream text;
  text << in.rdbuf();
  const auto slash = urdf_path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : urdf_path.substr(0, slash);
  return load_robot_model_from_string(text.str(), base_link, tip_link, out, dir)
      .with_context(urdf_path);
}

// ---------------------------------------------------------------------------------------------
// Kinematics

RobotData::RobotData(const RobotModel& model)
    : q(Eigen::VectorXd::Zero(model.nq)),
      X_WL(model.links.size(), Eigen::Isometry3d::Identity()),
      J_WTip(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nq)),
      ik_q(Eigen::VectorXd::Zero(model.nq)),
      ik_dq(Eigen::VectorXd::Zero(model.nq)),
      ik_best_q(Eigen::VectorXd::Zero(model.nq)),
      ik_J(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nq)),
      ik_locked(model.nq, 0) {
  forward_kinematics(model, *this, q);
}

bool check(const RobotModel& model, const RobotData& data) {
  const auto n = static_cast<Eigen::Index>(model.nq);
  return data.q.size() == n && data.X_WL.size() == model.links.size() && data.J_WTip.cols() == n &&
         data.ik_q.size() == n && data.ik_dq.size() == n && data.ik_best_q.size() == n &&
         data.ik_J.cols() == n && data.ik_locked.size() == static_cast<std::size_t>(n);
}

void forward_kinematics(const RobotModel& model, RobotData& data,
                        const Eigen::Ref<const Eigen::VectorXd>& q) {
  require(q.size() == model.nq && check(model, data),
          "forward_kinematics: q or data has the wrong size");
  data.q = q;
  data.X_WL[0] = data.X_WBase;
  // Links are stored parents first, so one pass places every link.
  for (std::size_t k = 0; k < model.joints.size(); ++k) {
    const RobotJoint& j = model.joints[k];
    Eigen::Isometry3d X_PC = j.X_PJ;
    if (j.type == JointType::kRevolute || j.type == JointType::kContinuous) {
      X_PC.linear() =
          j.X_PJ.linear() * Eigen::AngleAxisd(q[j.q_index], j.axis_J).toRotationMatrix();
    } else if (j.type == JointType::kPrismatic) {
      X_PC.translation() += j.X_PJ.linear() * (j.axis_J * q[j.q_index]);
    }
    data.X_WL[j.child_link] = data.X_WL[j.parent_link] * X_PC;
  }
  data.X_WTip = data.X_WL[model.tip_link];
}

void point_jacobian(const RobotModel& model, const RobotData& data, int link,
                    const Eigen::Vector3d& p_WP,
                    Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J) {
  require(check(model, data) && link >= 0 && link < static_cast<int>(model.links.size()) &&
              J.cols() == model.nq,
          "point_jacobian: bad link index, Jacobian size or data");
  J.setZero();
  // Walk from the link up to the base; each movable joint on the way contributes one column.
  for (int l = link; model.links[l].parent_joint >= 0;) {
    const RobotJoint& j = model.joints[model.links[l].parent_joint];
    l = j.parent_link;
    if (j.q_index < 0) continue;
    const Eigen::Isometry3d& X_WC = data.X_WL[j.child_link];
    const Eigen::Vector3d a_W = X_WC.linear() * j.axis_J;
    if (j.type == JointType::kPrismatic) {
      J.col(j.q_index) << Eigen::Vector3d::Zero(), a_W;
    } else {
      J.col(j.q_index) << a_W, a_W.cross(p_WP - X_WC.translation());
    }
  }
}

void compute_tip_jacobian(const RobotModel& model, RobotData& data) {
  point_jacobian(model, data, model.tip_link, data.X_WTip.translation(), data.J_WTip);
}

Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond quat(R);
  if (quat.w() < 0) quat.coeffs() *= -1;
  const double s = quat.vec().norm();
  if (s < 1e-12) return quat.vec() * (2.0 / quat.w());
  return quat.vec() * (2.0 * std::atan2(s, quat.w()) / s);
}

// ---------------------------------------------------------------------------------------------
// Inverse kinematics

namespace {

// Pose error of the tip in the world frame: [rotation vector of R_target R^T; p_target - p].
Eigen::Matrix<double, 6, 1> tip_error(const Eigen::Isometry3d& X_target,
                                      const Eigen::Isometry3d& X) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = rotation_log(X_target.linear() * X.linear().transpose());
  e.tail<3>() = X_target.translation() - X.translation();
  return e;
}

double clamp_to(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }

// One damped-least-squares step dq for error e, with joints pushing past a limit locked out.
void ik_step(const RobotModel& model, RobotData& d, const Eigen::Matrix<double, 6, 1>& e,
             double damping, double max_step) {
  std::fill(d.ik_locked.begin(), d.ik_locked.end(), std::uint8_t{0});
  for (int pass = 0; pass <= model.nq; ++pass) {
    // A = J Jᵀ + λ² I over the unlocked columns; dq = Jᵀ A⁻¹ e.
    Eigen::Matrix<double, 6, 6> A = damping * Eigen::Matrix<double, 6, 6>::Identity();
    for (int i = 0; i < model.nq; ++i) {
      if (!d.ik_locked[i]) A.noalias() += d.ik_J.col(i) * d.ik_J.col(i).transpose();
    }
    const Eigen::Matrix<double, 6, 1> y = A.ldlt().solve(e);
    double largest = 0;
    for (int i = 0; i < model.nq; ++i) {
      d.ik_dq[i] = d.ik_locked[i] ? 0.0 : d.ik_J.col(i).dot(y);
      largest = std::max(largest, std::abs(d.ik_dq[i]));
    }
    if (largest > max_step) d.ik_dq *= max_step / largest;
    // Lock joints sitting on a limit whose step points out of range, then solve again.
    bool locked_more = false;
    for (int i = 0; i < model.nq; ++i) {
      const double q = d.ik_q[i], dq = d.ik_dq[i];
      if (d.ik_locked[i] ||
          !((q <= model.q_lower[i] && dq < 0) || (q >= model.q_upper[i] && dq > 0))) {
        continue;
      }
      d.ik_locked[i] = 1;
      locked_more = true;
    }
    if (!locked_more) return;
  }
}

struct Attempt {
  bool converged = false;
  double cost = 0, position_error = 0, orientation_error = 0;
  int iterations = 0;
};

// Iterates from d.ik_q (already within limits) until converged or out of iterations.
Attempt ik_attempt(const RobotModel& model, RobotData& d, const Eigen::Isometry3d& X_target,
                   const IkOptions& opt) {
  Attempt best;
  best.cost = std::numeric_limits<double>::infinity();
  for (int it = 0;; ++it) {
    forward_kinematics(model, d, d.ik_q);
    const Eigen::Matrix<double, 6, 1> e = tip_error(X_target, d.X_WTip);
    const double rot = e.head<3>().norm(), pos = e.tail<3>().norm();
    if (e.squaredNorm() < best.cost) {
      best.cost = e.squaredNorm();
      best.position_error = pos;
      best.orientation_error = rot;
      d.ik_best_q = d.ik_q;
    }
    best.iterations = it;
    if (pos <= opt.position_tolerance && rot <= opt.orientation_tolerance) {
      best.converged = true;
      d.ik_best_q = d.ik_q;
      best.position_error = pos;
      best.orientation_error = rot;
      return best;
    }
    if (it == opt.max_iterations) return best;
    // Levenberg-Marquardt damping that fades as the error does (Sugihara 2011).
    compute_tip_jacobian(model, d);
    d.ik_J = d.J_WTip;
    ik_step(model, d, e, opt.min_damping + 0.5 * e.squaredNorm(), opt.max_step);
    for (int i = 0; i < model.nq; ++i) {
      d.ik_q[i] = clamp_to(d.ik_q[i] + d.ik_dq[i], model.q_lower[i], model.q_upper[i]);
    }
  }
}

// A configuration drawn uniformly within the limits (continuous joints in [-pi, pi]).
void random_configuration(const RobotModel& model, std::mt19937& rng, Eigen::VectorXd& q) {
  for (int i = 0; i < model.nq; ++i) {
    const double lo = std::isfinite(model.q_lower[i]) ? model.q_lower[i] : -M_PI;
    const double hi = std::isfinite(model.q_upper[i]) ? model.q_upper[i] : M_PI;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
}

}  // namespace

IkResult solve_ik(const RobotModel& model, RobotData& data, const Eigen::Isometry3d& X_WTip_target,
                  const Eigen::Ref<const Eigen::VectorXd>& q_seed, Eigen::VectorXd& q_out,
                  const IkOptions& options) {
  require(q_seed.size() == model.nq && check(model, data),
          "solve_ik: q_seed or data has the wrong size");
  if (q_out.size() != model.nq) q_out.resize(model.nq);
  // A non-finite seed entry starts from 0 (clamped); a non-finite target is refused.
  for (int i = 0; i < model.nq; ++i) {
    const double seed = std::isfinite(q_seed[i]) ? q_seed[i] : 0.0;
    data.ik_q[i] = clamp_to(seed, model.q_lower[i], model.q_upper[i]);
  }
  IkResult result;
  if (!X_WTip_target.matrix().allFinite()) {
    q_out = data.ik_q;
    forward_kinematics(model, data, q_out);
    result.position_error = result.orientation_error = std::numeric_limits<double>::quiet_NaN();
    return result;
  }
  double best_cost = std::numeric_limits<double>::infinity();
  std::mt19937 rng(options.seed);
  for (int attempt = 0; attempt <= options.max_restarts; ++attempt) {
    if (attempt > 0) random_configuration(model, rng, data.ik_q);
    const Attempt a = ik_attempt(model, data, X_WTip_target, options);
    result.iterations += a.iterations;
    result.restarts = attempt;
    // Keep the best configuration over all attempts; a converged one ends the search.
    if (a.converged || a.cost < best_cost) {
      best_cost = a.cost;
      q_out = data.ik_best_q;
      result.converged = a.converged;
      result.position_error = a.position_error;
      result.orientation_error = a.orientation_error;
    }
    if (a.converged) break;
  }
  forward_kinematics(model, data, q_out);
  return result;
}

// ---------------------------------------------------------------------------------------------
// Geometry for cameras and renderer

std::vector<Body> collision_bodies(const RobotModel& model, const RobotData& data) {
  require(check(model, data), "collision_bodies: data was built for another model");
  std::vector<Body> bodies;
  for (std::size_t i = 0; i < model.links.size(); ++i) {
    const RobotLink& link = model.links[i];
    if (link.collision_mesh.triangles.empty()) continue;
    Body b;
    b.name = link.name;
    b.label = Label::kRobot;
    b.mesh = link.collision_mesh;
    b.X_WB = data.X_WL[i];
    b.rgba = {0.92f, 0.92f, 0.92f, 1.0f};
    bodies.push_back(std::move(b));
  }
  return bodies;
}

}  // namespace pivot::sim
