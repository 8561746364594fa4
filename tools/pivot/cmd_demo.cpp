// `pivot demo`: the main job, the most complete pipeline that exists. Today: sample a shelf scene
// from the published ranges, capture it with the three-camera rig (Embree depth with noise, fused
// cloud), perceive it (shelf planes, object primitive and pose, contact candidates), draw debug
// images (OSMesa) with the estimate, generate the HFVC skill parameters from the estimate, execute
// the best-looking one in the contact engine (Ipopt synthesis every control step, the execution
// law driving the fingertip, the arm following by IK), log everything, and print the estimate
// beside the truth, the skill's outcome and the log's summary.
#include <CLI/CLI.hpp>
#include <filesystem>

#include "commands.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::tools {

void add_demo_command(CLI::App& app) {
  struct Args {
    std::string out = "demo.mcap", png_dir;
    std::uint64_t seed = 1;
  };
  auto a = std::make_shared<Args>();
  CLI::App* demo = app.add_subcommand(
      "demo", "The main job: generate a scene, capture and log it, write its debug images");
  demo->add_option("--out,-o", a->out, "MCAP file to write")->capture_default_str();
  demo->add_option("--seed", a->seed, "random seed")->capture_default_str();
  demo->add_option("--png-dir", a->png_dir, "folder for debug images (default: beside the log)");
  demo->callback([a] {
    sim::Scene scene;
    const logs::Status s = sim::sample_scene(a->seed, {}, scene);
    if (!s.is_ok()) throw CommandError("sampling a scene: " + s.message());
    const std::string dir =
        a->png_dir.empty() ? std::filesystem::path(a->out).parent_path().string() : a->png_dir;
    write_scene_log(scene, a->out, dir.empty() ? "." : dir, /*with_perception=*/true,
                    /*push_seconds=*/0, /*with_skill=*/true);
    print_log_summary(a->out);
  });
}

}  // namespace pivot::tools
