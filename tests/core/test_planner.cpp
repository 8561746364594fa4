// The planner's search on hand-built graphs (no simulator): expansion order from costs computed by
// hand, early stop, depth and expansion limits, softmax pruning frequencies against their exact
// probabilities, the budget, the scorer's batching, bad probabilities and the goal's symmetries.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <thread>

#include "pivot/planner.hpp"

namespace pivot {
namespace {

// A graph over positions along x (identity rotations): from each state at x (rounded to mm), the
// listed edges (target x, probability, group). Actions carry their edge's index in pick_place.
struct Edge {
  double to, p;
  int group;
};
using Graph = std::map<long, std::vector<Edge>>;
long key(double x) { return std::lround(x * 1000); }

Eigen::Isometry3d at_x(double x) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, 0, 0.05);
  return X;
}

class GraphGenerator final : public ActionGenerator {
 public:
  explicit GraphGenerator(Graph g) : graph_(std::move(g)) {}
  logs::Status actions(const ObjectPrimitive& state, std::span<const EnvironmentPlane>, int,
                       std::vector<PlannerAction>& out) override {
    ++calls;
    if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    out.clear();
    auto it = graph_.find(key(state.X_WO.translation().x()));
    if (it == graph_.end()) return logs::Status::ok();
    for (std::size_t i = 0; i < it->second.size(); ++i) {
      PlannerAction a;
      a.kind = kind;  // by default not HFVC: the planner encodes nothing
      a.pick_place = static_cast<int>(i);
      a.X_WO_next = at_x(it->second[i].to);
      a.group = it->second[i].group;
      a.scored = true;
      a.fixed_probability = it->second[i].p;  // the scorer below reads it from here
      out.push_back(a);
    }
    return logs::Status::ok();
  }
  int calls = 0;
  int delay_ms = 0;
  ActionKind kind = ActionKind::kPickPlace;

 private:
  Graph graph_;
};

// Returns the probability the graph stored in fixed_probability; counts calls and actions.
class TableScorer final : public PreconditionScorer {
 public:
  logs::Status score(const PlanningScene&, std::span<const PlannerAction> actions,
                     std::span<double> p) override {
    ++calls;
    batch_sizes.push_back(static_cast<int>(actions.size()));
    for (std::size_t i = 0; i < actions.size(); ++i) p[i] = actions[i].fixed_probability;
    return logs::Status::ok();
  }
  std::string name() const override { return "table"; }
  int calls = 0;
  std::vector<int> batch_sizes;
};

// As TableScorer, with a dynamics head that predicts `delta` for every action of group `group`
// (zero for the others).
class DynamicsScorer final : public PreconditionScorer {
 public:
  logs::Status score(const PlanningScene&, std::span<const PlannerAction>,
                     std::span<double>) override {
    return logs::Status::error("DynamicsScorer: score() called in a dynamics plan");
  }
  bool has_dynamics() const override { return true; }
  logs::Status score_dynamics(const PlanningScene&, std::span<const PlannerAction> actions,
                              std::span<double> p,
                              std::span<std::array<double, 3>> deltas) override {
    for (std::size_t i = 0; i < actions.size(); ++i) {
      p[i] = actions[i].fixed_probability;
      deltas[i] = actions[i].group == group ? delta : std::array<double, 3>{0, 0, 0};
    }
    return logs::Status::ok();
  }
  std::string name() const override { return "dynamics table"; }
  int group = 0;
  std::array<double, 3> delta{0, 0, 0};
};

PlanningProblem problem_from(double x0, double xg) {
  PlanningProblem pr;
  pr.object.type = PrimitiveType::kCuboid;
  pr.object.dimensions = Eigen::Vector3d(0.05, 0.08, 0.1);
  pr.object.X_WO = at_x(x0);
  pr.object_xyz = {static_cast<float>(x0), 0, 0.05f};
  pr.X_WO_goal = at_x(xg);
  return pr;
}

TEST(Planner, ExpandsTheLeastFFirstAsComputedByHand) {
  // From 0 towards a goal at 1.0: A to 0.3 with p 0.9, B to 0.2 with p 0.5.
  // f(A) = 0.3 + 0.9·0.7 + 0.1·1 = 1.03; f(B) = 0.2 + 0.5·0.8 + 0.5·1 = 1.10: A first.
  // From A (0.3): C to 0.5 with p 0.2: f(C) = 0.5 + 0.2·0.5 + 0.8 = 1.40 > f(B): B second.
  Graph g;
  g[key(0.0)] = {{0.3, 0.9, 0}, {0.2, 0.5, 1}};
  g[key(0.3)] = {{0.5, 0.2, 0}};
  g[key(0.2)] = {};
  GraphGenerator gen(g);
  TableScorer scorer;
  PlannerOptions o;
  o.max_expansions = 3;
  o.path_cost_weight = 1;  // A*'s f (the default orders by h alone)
  PlanResult r;
  ASSERT_TRUE(plan(problem_from(0, 1.0), gen, scorer, o, r).is_ok());
  ASSERT_EQ(r.expansion_order.size(), 3u);
  EXPECT_EQ(r.expansion_order[0], 0);
  EXPECT_NEAR(r.nodes[r.expansion_order[1]].X_WO.translation().x(), 0.3, 1e-12);
  EXPECT_NEAR(r.nodes[r.expansion_order[2]].X_WO.translation().x(), 0.2, 1e-12);
  EXPECT_NEAR(r.nodes[1].g + r.nodes[1].h, 1.03, 1e-9);
  EXPECT_NEAR(r.nodes[2].g + r.nodes[2].h, 1.10, 1e-9);
  // No path: the best frontier state is C (the only unexpanded one), reached through A.
  EXPECT_EQ(r.outcome, PlanOutcome::kPartial);
  ASSERT_EQ(r.path.size(), 2u);
  EXPECT_NEAR(r.nodes[r.path.back()].X_WO.translation().x(), 0.5, 1e-12);
}

TEST(Planner, StopsAtTheFirstGeneratedGoalAndScoresOncePerExpansion) {
  // 0 → {0.1, 0.2}; 0.1 → {0.5 (goal, p 0.5), 0.15, 0.497 (goal, p 0.7)}: two goals are generated
  // in the second expansion and the search stops after it, at the likelier (f = g + 0.3 against
  // g + 0.5).
  Graph g;
  g[key(0.0)] = {{0.1, 0.9, 0}, {0.2, 0.1, 1}};
  g[key(0.1)] = {{0.505, 0.5, 0}, {0.15, 0.7, 1}, {0.497, 0.7, 2}};
  GraphGenerator gen(g);
  TableScorer scorer;
  PlanResult r;
  ASSERT_TRUE(plan(problem_from(0, 0.5), gen, scorer, {}, r).is_ok());
  EXPECT_EQ(r.outcome, PlanOutcome::kFound);
  EXPECT_EQ(r.expansion_order.size(), 2u);
  EXPECT_EQ(scorer.calls, 2);
  EXPECT_EQ(scorer.batch_sizes, (std::vector<int>{2, 3}));
  EXPECT_EQ(r.nodes.size(), 6u);  // root, two children, their three
  ASSERT_EQ(r.path.size(), 2u);
  EXPECT_TRUE(r.nodes[r.path[1]].goal);
  EXPECT_NEAR(r.nodes[r.path[1]].X_WO.translation().x(), 0.497, 1e-12);
  EXPECT_NEAR(r.nodes[r.path[0]].X_WO.translation().x(), 0.1, 1e-12);
}

TEST(Planner, AnUnlikelyGoalEdgeDoesNotEndTheSearch) {
  // 0 → {the goal with p 0.05, 0.25 with p 0.9}; 0.25 → {the goal with p 0.9}. With the default
  // min_goal_probability 0.1 the search goes on to the likely two-step path; with 0 (the
  // appendix's rule) it stops at the unlikely edge.
  Graph g;
  g[key(0.0)] = {{0.5, 0.05, 0}, {0.25, 0.9, 1}};
  g[key(0.25)] = {{0.5, 0.9, 0}};
  g[key(0.5)] = {{0.9, 1.0, 0}};  // never asked: goal states are not expanded
  GraphGenerator gen(g);
  TableScorer scorer;
  PlanResult r;
  ASSERT_TRUE(plan(problem_from(0, 0.5), gen, scorer, {}, r).is_ok());
  EXPECT_EQ(r.outcome, PlanOutcome::kFound);
  ASSERT_EQ(r.path.size(), 2u);
  EXPECT_NEAR(r.nodes[r.path[0]].X_WO.translation().x(), 0.25, 1e-12);
  EXPECT_EQ(gen.calls, 2);
  PlannerOptions appendix;
  appendix.min_goal_probability = 0;
  ASSERT_TRUE(plan(problem_from(0, 0.5), gen, scorer, appendix, r).is_ok());
  ASSERT_EQ(r.path.size(), 1u);
  EXPECT_NEAR(r.nodes[r.path[0]].probability, 0.05, 1e-12);
}

TEST(Planner, APathCostWeightOfZeroExpandsByTheHeuristicAlone) {
  // From 0 towards 1.0: A to 0.1 with p 0.9 (g 0.1, h = 0.9·0.9 + 0.1 = 0.91, f 1.01), B to 0.6
  // with p 0.8 (g 0.6, h = 0.8·0.4 + 0.2 = 0.52, f 1.12). A* expands A second; greedy (weight 0)
  // expands B, and weight 0.5 orders by 0.5·g + h (A 0.96, B 0.82): B.
  Graph g;
  g[key(0.0)] = {{0.1, 0.9, 0}, {0.6, 0.8, 1}};
  g[key(0.1)] = {};
  g[key(0.6)] = {};
  GraphGenerator gen(g);
  TableScorer scorer;
  for (const auto& [weight, second] : {std::pair{1.0, 0.1}, {0.0, 0.6}, {0.5, 0.6}}) {
    PlannerOptions o;
    o.max_expansions = 2;
    o.path_cost_weight = weight;
    PlanResult r;
    ASSERT_TRUE(plan(problem_from(0, 1.0), gen, scorer, o, r).is_ok());
    ASSERT_EQ(r.expansion_order.size(), 2u);
    EXPECT_NEAR(r.nodes[r.expansion_order[1]].X_WO.translation().x(), second, 1e-12)
        << "weight " << weight;
    EXPECT_NEAR(r.nodes[1].h, 0.91, 1e-9);
    EXPECT_NEAR(r.nodes[2].h, 0.52, 1e-9);
  }
  PlannerOptions bad;
  bad.path_cost_weight = -1;
  PlanResult r;
  EXPECT_NE(plan(problem_from(0, 1.0), gen, scorer, bad, r).message().find("path_cost_weight"),
            std::string::npos);
}

TEST(Planner, PathProbabilityJudgesAPlanByEveryEdgeOnIt) {
  // Greedy, goal edges kept at p >= 0.6. From 0 towards 1.0: A to 0.5 (p 0.6, h = 0.6·0.5 + 0.4 =
  // 0.70), B to 0.2 (p 0.9, h = 0.9·0.8 + 0.1 = 0.82); A is expanded first. A → the goal with p
  // 0.95: by the edge alone (the appendix) a plan through A; by the path, 0.6·0.95 = 0.57 < 0.6, so
  // the search goes on to B, whose goal edge (p 0.9) makes a path of 0.81, h = 0.19.
  Graph g;
  g[key(0.0)] = {{0.5, 0.6, 0}, {0.2, 0.9, 1}};
  g[key(0.5)] = {{1.0, 0.95, 0}};
  g[key(0.2)] = {{1.0, 0.9, 0}};
  GraphGenerator gen(g);
  TableScorer scorer;
  PlannerOptions o;
  o.path_cost_weight = 0;
  o.min_goal_probability = 0.6;
  PlanResult r;
  ASSERT_TRUE(plan(problem_from(0, 1.0), gen, scorer, o, r).is_ok());
  ASSERT_EQ(r.outcome, PlanOutcome::kFound);
  ASSERT_EQ(r.path.size(), 2u);
  EXPECT_NEAR(r.nodes[r.path[0]].X_WO.translation().x(), 0.5, 1e-12);
  EXPECT_NEAR(r.nodes[r.path[1]].h, 0.05, 1e-9);  // 0.95·0 + 0.05·1
  o.path_probability = true;
  ASSERT_TRUE(plan(problem_from(0, 1.0), gen, scorer, o, r).is_ok());
  ASSERT_EQ(r.outcome, PlanOutcome::kFound);
  ASSERT_EQ(r.path.size(), 2u);
  EXPECT_NEAR(r.nodes[r.path[0]].X_WO.translation().x(), 0.2, 1e-12);
  EXPECT_NEAR(r.nodes[r.path[1]].path_probability, 0.81, 1e-12);
  EXPECT_NEAR(r.nodes[r.path[1]].h, 0.19, 1e-9);
  EXPECT_EQ(r.expansion_order.size(), 3u);  // the start, A, B
}

TEST(Planner, AStateTheTaskHasActedFromIsPenalisedOncePerVisit) {
  // With revisit_penalty 1 (off by default). The loop acted at A (0.9) and then moved to B (0.7);
  // the goal is at 1.0. From B: back to A with p 0.99 (h = 0.99·0.1 + 0.01 = 0.109) or to F (0.75)
  // with p 0.5 (h = 0.5·0.25 + 0.5 = 0.625). From A a goal edge of p 0.2, from F one of p 0.5.
  // Without the memory the search expands A, finds its goal edge and plans B → A → goal: the next
  // skill undoes the last one, and the loop oscillates. With A visited, its h is 1.109 (2.109 after
  // two visits): F is expanded first and the plan goes B → F → goal.
  Graph g;
  g[key(0.7)] = {{0.9, 0.99, 0}, {0.75, 0.5, 1}};
  g[key(0.9)] = {{1.0, 0.2, 0}, {0.7, 0.99, 1}};
  g[key(0.75)] = {{1.0, 0.5, 0}};
  GraphGenerator gen(g);
  TableScorer scorer;
  PlannerOptions off;  // the default
  PlannerOptions on;
  on.revisit_penalty = 1;
  PlanningProblem pr = problem_from(0.7, 1.0);
  pr.visited = {at_x(0.9)};
  PlanResult r;
  ASSERT_TRUE(plan(pr, gen, scorer, off, r).is_ok());
  ASSERT_EQ(r.outcome, PlanOutcome::kFound);
  ASSERT_EQ(r.path.size(), 2u);
  EXPECT_NEAR(r.nodes[r.path[0]].X_WO.translation().x(), 0.9, 1e-12);
  EXPECT_NEAR(r.nodes[1].h, 0.109, 1e-9);
  for (int visits = 1; visits <= 2; ++visits) {
    pr.visited.assign(static_cast<std::size_t>(visits), at_x(0.9));
    pr.visited.push_back(at_x(0.3));  // elsewhere: no penalty
    ASSERT_TRUE(plan(pr, gen, scorer, on, r).is_ok());
    ASSERT_EQ(r.outcome, PlanOutcome::kFound);
    ASSERT_EQ(r.path.size(), 2u);
    EXPECT_NEAR(r.nodes[r.path[0]].X_WO.translation().x(), 0.75, 1e-12);
    EXPECT_NEAR(r.nodes[1].h, 0.109 + visits, 1e-9);
    EXPECT_NEAR(r.nodes[2].h, 0.625, 1e-9);
  }
  pr.visited = {at_x(std::nan(""))};
  EXPECT_NE(plan(pr, gen, scorer, on, r).message().find("visited pose 0"), std::string::npos);
  PlannerOptions bad;
  bad.revisit_penalty = -1;
  EXPECT_NE(plan(problem_from(0.7, 1.0), gen, scorer, bad, r).message().find("revisit_penalty"),
            std::string::npos);
}

TEST(Planner, KeepsToTheDepthAndExpansionLimits) {
  // A chain 0 → 0.1 → 0.2 → 0.3 → 0.4 (goal): four actions, one more than the depth allows.
  Graph g;
  for (int i = 0; i < 4; ++i) g[key(0.1 * i)] = {{0.1 * (i + 1), 1.0, 0}};
  GraphGenerator gen(g);
  TableScorer scorer;
  PlanResult r;
  ASSERT_TRUE(plan(problem_from(0, 0.4), gen, scorer, {}, r).is_ok());
  EXPECT_EQ(r.outcome, PlanOutcome::kPartial);
  for (const PlanNode& n : r.nodes) EXPECT_LE(n.depth, 3);
  EXPECT_EQ(r.path.size(), 3u);
  // With depth 4 the goal is found.
  PlannerOptions deep;
  deep.max_depth = 4;
  ASSERT_TRUE(plan(problem_from(0, 0.4), gen, scorer, deep, r).is_ok());
  EXPECT_EQ(r.outcome, PlanOutcome::kFound);
  EXPECT_EQ(r.path.size(), 4u);
  // A wide tree: never more expansions than allowed.
  Graph wide;
  for (int i = 0; i < 40; ++i) wide[key(0.01 * i)] = {{0.01 * (i + 1), 0.5, 0}, {-0.3, 0.5, 1}};
  GraphGenerator gw(wide);
  PlannerOptions three;
  three.max_expansions = 3;
  three.max_depth = 100;
  ASSERT_TRUE(plan(problem_from(0, 2.0), gw, scorer, three, r).is_ok());
  EXPECT_EQ(r.expansion_order.size(), 3u);
  EXPECT_EQ(gw.calls, 3);
}

TEST(Planner, PrunesEachSubgoalGroupToOneDrawnBySoftmax) {
  // One group of two actions to the same pose, p = 1 and p = 0: with T = 1 the first is kept with
  // probability e / (1 + e) = 0.7311; with T = 0.25, e⁴ / (1 + e⁴) = 0.9820. Over 4000 seeds the
  // frequency is within 4 standard deviations.
  Graph g;
  g[key(0.0)] = {{0.1, 1.0, 7}, {0.1, 0.0, 7}, {0.2, 0.4, -1}};
  for (double t : {1.0, 0.25}) {
    const double expected = std::exp(1 / t) / (1 + std::exp(1 / t));
    int first = 0;
    const int n = 4000;
    for (int seed = 1; seed <= n; ++seed) {
      GraphGenerator gen(g);
      TableScorer scorer;
      PlannerOptions o;
      o.max_expansions = 1;
      o.seed = static_cast<std::uint64_t>(seed);
      o.softmax_temperature = t;
      PlanResult r;
      ASSERT_TRUE(plan(problem_from(0, 1.0), gen, scorer, o, r).is_ok());
      ASSERT_EQ(r.nodes.size(), 3u);  // root, one of the group, the ungrouped action
      first += r.nodes[1].action.pick_place == 0;
      EXPECT_EQ(r.nodes[2].action.pick_place, 2);
    }
    const double sd = std::sqrt(expected * (1 - expected) / n);
    EXPECT_NEAR(static_cast<double>(first) / n, expected, 4 * sd) << "T = " << t;
  }
  // Without pruning every action stays; the same seed gives the same draw.
  GraphGenerator gen(g);
  TableScorer scorer;
  PlannerOptions all;
  all.max_expansions = 1;
  all.prune_same_subgoal = false;
  PlanResult r;
  ASSERT_TRUE(plan(problem_from(0, 1.0), gen, scorer, all, r).is_ok());
  EXPECT_EQ(r.nodes.size(), 4u);
}

TEST(Planner, StopsWhenTheBudgetIsSpent) {
  // Each expansion takes 30 ms; a 0.1 s budget cannot fit 10 of them.
  Graph wide;
  for (int i = 0; i < 40; ++i) wide[key(0.01 * i)] = {{0.01 * (i + 1), 0.5, 0}};
  GraphGenerator gen(wide);
  gen.delay_ms = 30;
  TableScorer scorer;
  PlannerOptions o;
  o.budget = 0.1;
  o.max_depth = 100;
  PlanResult r;
  ASSERT_TRUE(plan(problem_from(0, 2.0), gen, scorer, o, r).is_ok());
  EXPECT_TRUE(r.budget_reached);
  EXPECT_GE(r.expansion_order.size(), 1u);
  EXPECT_LT(r.expansion_order.size(), 10u);
  EXPECT_EQ(r.outcome, PlanOutcome::kPartial);
}

TEST(Planner, FixedProbabilitiesAreNotScoredAndBadOnesAreErrors) {
  class Fixed final : public ActionGenerator {
   public:
    double p = 0.3;
    logs::Status actions(const ObjectPrimitive&, std::span<const EnvironmentPlane>, int,
                         std::vector<PlannerAction>& out) override {
      out.assign(1, PlannerAction{});
      out[0].kind = ActionKind::kPickPlace;
      out[0].X_WO_next = at_x(0.3);
      out[0].scored = false;
      out[0].fixed_probability = p;
      return logs::Status::ok();
    }
  } gen;
  TableScorer scorer;
  PlanResult r;
  ASSERT_TRUE(plan(problem_from(0, 1.0), gen, scorer, {}, r).is_ok());
  EXPECT_EQ(scorer.calls, 0);
  EXPECT_EQ(r.scored, 0);
  EXPECT_NEAR(r.nodes[1].probability, 0.3, 0);
  gen.p = 1.5;
  const logs::Status s = plan(problem_from(0, 1.0), gen, scorer, {}, r);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("has probability 1.5"), std::string::npos) << s.message();
  gen.p = std::nan("");
  EXPECT_FALSE(plan(problem_from(0, 1.0), gen, scorer, {}, r).is_ok());
}

TEST(Planner, GoalTestUsesThePrimitivesSymmetries) {
  ObjectPrimitive box;
  box.type = PrimitiveType::kCuboid;
  box.dimensions = Eigen::Vector3d(0.05, 0.08, 0.1);
  PlannerOptions o;
  const Eigen::Isometry3d A = at_x(0);
  Eigen::Isometry3d B = A;
  B.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(at_goal(box, A, B, o));  // a box turned half a turn looks the same
  B.linear() = Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_FALSE(at_goal(box, A, B, o));  // a quarter turn does not (its sides differ)
  EXPECT_NEAR(pose_distance(box, A, B, 0.5), 0.25 * M_PI, 1e-9);
  B = A;
  B.translation().x() += 0.014;
  EXPECT_TRUE(at_goal(box, A, B, o));
  B.translation().x() += 0.002;
  EXPECT_FALSE(at_goal(box, A, B, o));
  ObjectPrimitive can = box;
  can.type = PrimitiveType::kCylinder;
  B = A;
  B.linear() = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(at_goal(can, A, B, o));  // any turn about a cylinder's axis
  // The start at the goal: nothing to plan.
  Graph none;
  GraphGenerator gen(none);
  TableScorer scorer;
  PlanResult r;
  ASSERT_TRUE(plan(problem_from(0.2, 0.205), gen, scorer, o, r).is_ok());
  EXPECT_EQ(r.outcome, PlanOutcome::kAtGoal);
  EXPECT_TRUE(r.path.empty());
  // A start without actions: no plan, with the reason.
  ASSERT_TRUE(plan(problem_from(0.2, 1.0), gen, scorer, o, r).is_ok());
  EXPECT_EQ(r.outcome, PlanOutcome::kNoAction);
  PlannerOptions bad;
  bad.max_depth = 0;
  EXPECT_EQ(plan(problem_from(0.2, 1.0), gen, scorer, bad, r).message(),
            "planner: max_depth must be at least 1");
}

TEST(Planner, DynamicsCorrectTheSuccessorOfEachHfvcAction) {
  // From 0 towards 0.5: group 0's subgoal is 0.45, 5 cm short of the goal; the head predicts the
  // object ends 4.5 cm farther along x, inside the 1.5 cm: with dynamics the first expansion finds
  // the goal there (the action keeps its subgoal), without them no depth-1 state is a goal.
  Graph g;
  g[key(0.0)] = {{0.45, 0.8, 0}, {0.2, 0.9, 1}};
  GraphGenerator gen(g);
  gen.kind = ActionKind::kHfvc;
  DynamicsScorer scorer;
  scorer.delta = {0.045, 0.0, 0.0};
  PlannerOptions o;
  o.use_dynamics = true;
  o.max_expansions = 1;
  PlanResult r;
  ASSERT_TRUE(plan(problem_from(0, 0.5), gen, scorer, o, r).is_ok());
  EXPECT_EQ(r.outcome, PlanOutcome::kFound);
  ASSERT_EQ(r.path.size(), 1u);
  const PlanNode& n = r.nodes[r.path[0]];
  EXPECT_NEAR(n.X_WO.translation().x(), 0.495, 1e-12);
  EXPECT_NEAR(n.action.X_WO_next.translation().x(), 0.45, 1e-12);
  EXPECT_NEAR(n.g, 0.495, 1e-9);  // the edge cost runs to the corrected pose
  o.use_dynamics = false;
  TableScorer plain;
  ASSERT_TRUE(plan(problem_from(0, 0.5), gen, plain, o, r).is_ok());
  EXPECT_EQ(r.outcome, PlanOutcome::kPartial);

  // A turn: dyaw about world z through the subgoal's origin, then the shift.
  Eigen::Isometry3d X = at_x(0.3);
  X.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Isometry3d Y = apply_planar_delta(X, {0.01, -0.02, 0.25});
  EXPECT_TRUE(Y.translation().isApprox(Eigen::Vector3d(0.31, -0.02, 0.05), 1e-12));
  EXPECT_TRUE(Y.linear().isApprox(
      Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitZ()).toRotationMatrix() * X.linear(), 1e-12));

  // A scorer without the head, and a head that predicts NaN, are errors.
  o.use_dynamics = true;
  logs::Status s = plan(problem_from(0, 0.5), gen, plain, o, r);
  EXPECT_NE(s.message().find("dynamics head"), std::string::npos) << s.message();
  scorer.delta = {0.0, std::nan(""), 0.0};
  s = plan(problem_from(0, 0.5), gen, scorer, o, r);
  EXPECT_NE(s.message().find("non-finite predicted delta"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace pivot
