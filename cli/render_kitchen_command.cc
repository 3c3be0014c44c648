// `spirl render-kitchen`: a filmstrip PNG (and optionally an animated GIF) of one kitchen
// episode, rendered off-screen by MuJoCo (EGL, Mesa's software renderer): either an episode
// of a kitchen dataset (from its observations, which hold every joint), a fresh scripted
// episode, or an episode of a trained policy (`--run`: a `spirl train` run directory's
// config.pbtxt and agent.spirlts, on the run's own task); the last two from true states.

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command_registry.h"
#include "collect/kitchen/kitchen_collector.h"
#include "common/dataset/dataset_reader.h"
#include "envs/block_stack/gif_image.h"
#include "envs/kitchen/kitchen_renderer.h"
#include "envs/seeding.h"
#include "train/trained_policy.h"

namespace spirl::cli {
namespace {

namespace kitchen = envs::kitchen;

struct RenderFlags {
  std::string out = "kitchen.png";
  std::string gif;
  int gif_stride = 2;
  std::string dataset;
  std::string run;
  std::string agent;
  bool stochastic = false;
  int64_t episode = 0;
  uint64_t seed = 0;
  double action_noise = 0.1;
  std::string subtasks = "microwave,kettle,burner_knob,light_switch";
  int frames = 8;
  int columns = 4;
  int width = 360;
  int height = 270;
};

// Steps 0, ..., length - 1 spread evenly over `frames` pictures (first and last included).
std::vector<int> FrameSteps(int length, int frames) {
  std::vector<int> steps;
  const int n = std::max(1, std::min(frames, length));
  for (int k = 0; k < n; ++k)
    steps.push_back(n == 1 ? 0 : static_cast<int>(int64_t(k) * (length - 1) / (n - 1)));
  return steps;
}

// "t = 40   done 2/4": the subtasks whose goal holds in the observed state.
std::string Label(int step, std::span<const float> obs) {
  kitchen::ObjectState s;
  s.door_angle = obs[8];
  s.kettle_x = obs[10];
  s.kettle_y = obs[11];
  s.kettle_z = obs[12];
  s.kettle_upright = 1.0 - 2.0 * (obs[14] * obs[14] + obs[15] * obs[15]);
  s.kettle_speed = std::sqrt(obs[17] * obs[17] + obs[18] * obs[18] + obs[19] * obs[19]);
  s.knob_angle = obs[23];
  s.switch_position = obs[25];
  int done = 0;
  for (kitchen::Subtask t : kitchen::kAllSubtasks)
    done += kitchen::SubtaskAtGoal(t, s, kitchen::SubtaskGoals{}) ? 1 : 0;
  return "t = " + std::to_string(step) + "   done " + std::to_string(done) + "/4";
}

int Fail(int code, const std::string& message) {
  std::fprintf(stderr, "spirl render-kitchen: %s\n", message.c_str());
  return code;
}

StatusOr<std::vector<kitchen::Subtask>> ParsePlan(const std::string& text) {
  std::vector<kitchen::Subtask> plan;
  std::stringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (name.empty()) continue;
    SPIRL_ASSIGN_OR_RETURN(kitchen::Subtask s, kitchen::SubtaskFromName(name));
    plan.push_back(s);
  }
  if (plan.empty()) return InvalidArgumentError("--subtasks names no subtask");
  return plan;
}

int RunRender(const RenderFlags& flags) {
  envs::KitchenRenderOptions render_options;
  render_options.width = flags.width;
  render_options.height = flags.height;
  std::vector<envs::RgbImage> frames, animation;
  // Flags first (usage errors even where nothing can render), then the GL context.
  StatusOr<std::vector<kitchen::Subtask>> plan = ParsePlan(flags.subtasks);
  if (flags.dataset.empty() && flags.run.empty() && !plan.ok())
    return Fail(kExitUsage, plan.status().ToString());
  if (!(flags.action_noise >= 0.0 && flags.action_noise <= 1.0))
    return Fail(kExitUsage, "--action-noise must be in [0, 1]");
  auto renderer =
      envs::KitchenRenderer::Create(envs::KitchenEnv::SharedModel().get(), render_options);
  if (!renderer.ok()) return Fail(kExitFailure, renderer.status().ToString());
  if (!flags.dataset.empty()) {
    auto reader = dataset::DatasetReader::Open(flags.dataset);
    if (!reader.ok()) return Fail(kExitFailure, reader.status().ToString());
    const dataset::DatasetHeader& header = (*reader)->header();
    if (header.domain != "kitchen" || header.obs_dim < 27 || header.PartNameOf(10) != "kettle")
      return Fail(kExitUsage, flags.dataset + " is not a kitchen dataset");
    dataset::Episode episode;
    for (int64_t k = 0; k <= flags.episode; ++k) {
      auto more = (*reader)->Next(&episode);
      if (!more.ok()) return Fail(kExitFailure, more.status().ToString());
      if (!*more)
        return Fail(kExitUsage, "the dataset has only " + std::to_string(k) + " episodes");
    }
    for (int t : FrameSteps(episode.length(), flags.frames)) {
      const auto obs = episode.observation(t, header.obs_dim);
      frames.push_back((*renderer)->RenderObservation(obs, Label(t, obs)));
    }
    for (int t = 0; !flags.gif.empty() && t < episode.length(); t += flags.gif_stride) {
      const auto obs = episode.observation(t, header.obs_dim);
      animation.push_back((*renderer)->RenderObservation(obs, Label(t, obs)));
    }
    std::fprintf(stderr, "render-kitchen: dataset episode %lld of %d steps, return %.0f\n",
                 static_cast<long long>(flags.episode), episode.length(), [&] {
                   double sum = 0;
                   for (float r : episode.rewards) sum += r;
                   return sum;
                 }());
  } else if (!flags.run.empty()) {
    auto policy = train::TrainedPolicy::Load(flags.run, flags.agent);
    if (!policy.ok()) return Fail(kExitUsage, policy.status().ToString());
    auto* env = dynamic_cast<envs::KitchenEnv*>(&(*policy)->env());
    if (env == nullptr) return Fail(kExitUsage, flags.run + " is not a kitchen run");
    const int nq = env->model()->nq;
    std::vector<std::vector<float>> observations;  // [t]: before step t, then the last one
    std::vector<std::vector<double>> states;       // the joint positions with them
    const envs::EpisodeResult episode =
        (*policy)->Play(flags.seed, flags.stochastic, [&](int, std::span<const float> obs) {
          observations.emplace_back(obs.begin(), obs.end());
          states.emplace_back(env->data()->qpos, env->data()->qpos + nq);
        });
    auto picture = [&](int t) {
      return (*renderer)->RenderQpos(states[t], Label(t, observations[t]));
    };
    for (int t : FrameSteps(episode.length + 1, flags.frames)) frames.push_back(picture(t));
    for (int t = 0; !flags.gif.empty() && t <= episode.length; t += flags.gif_stride)
      animation.push_back(picture(t));
    std::fprintf(stderr,
                 "render-kitchen: %s policy episode of %d steps, return %.0f, %d subtasks "
                 "completed\n",
                 flags.stochastic ? "stochastic" : "deterministic", episode.length, episode.ret,
                 env->subtasks_completed());
  } else {
    // The target task's environment, rewarding the plan's subtasks in the plan's order.
    envs::KitchenEnvOptions env_options;
    env_options.tasks = *plan;
    auto env = envs::KitchenEnv::Create(env_options);
    if (!env.ok()) return Fail(kExitUsage, env.status().ToString());
    collect::KitchenPolicyOptions policy_options;
    policy_options.action_noise = flags.action_noise;
    collect::KitchenScriptedPolicy policy(*plan, policy_options);
    std::vector<float> obs((*env)->observation_spec().dim);
    (*env)->Reset(flags.seed, obs);
    std::mt19937_64 rng(envs::DeriveSeed(flags.seed, 1));
    const int nq = (*env)->model()->nq;
    std::vector<std::vector<float>> observations;
    std::vector<std::vector<double>> states;
    double ret = 0;
    while (true) {
      observations.push_back(obs);
      states.emplace_back((*env)->data()->qpos, (*env)->data()->qpos + nq);
      if (policy.finished() || (*env)->done()) break;
      float action[4];
      policy.Act(**env, rng, action);
      ret += (*env)->Step(action, obs).reward;
    }
    policy.EndEpisode(**env);
    const int length = static_cast<int>(states.size()) - 1;
    auto picture = [&](int t) {
      return (*renderer)->RenderQpos(states[t], Label(t, observations[t]));
    };
    for (int t : FrameSteps(length + 1, flags.frames)) frames.push_back(picture(t));
    for (int t = 0; !flags.gif.empty() && t <= length; t += flags.gif_stride)
      animation.push_back(picture(t));
    std::fprintf(stderr, "render-kitchen: scripted episode (%s) of %d steps, return %.0f\n",
                 kitchen::SubtaskListString(*plan).c_str(), length, ret);
  }
  if (Status written = envs::WritePng(flags.out, envs::KitchenFilmstrip(frames, flags.columns));
      !written.ok()) {
    return Fail(kExitFailure, written.ToString());
  }
  if (!flags.gif.empty()) {
    // Control steps are 80 ms (frame_skip 40 x 2 ms): real time at every stride-th step.
    if (Status written = envs::WriteGif(flags.gif, animation, 8 * flags.gif_stride);
        !written.ok()) {
      return Fail(kExitFailure, written.ToString());
    }
  }
  std::printf("{\"out\":\"%s\",\"frames\":%zu,\"gif\":\"%s\",\"gif_frames\":%zu}\n",
              flags.out.c_str(), frames.size(), flags.gif.c_str(), animation.size());
  return kExitOk;
}

std::function<int()> SetupRender(CLI::App* app) {
  auto flags = std::make_shared<RenderFlags>();
  app->add_option("--out,-o", flags->out, "PNG file to write")->capture_default_str();
  app->add_option("--dataset", flags->dataset,
                  "Render an episode of this kitchen dataset (else a scripted episode)");
  app->add_option("--run", flags->run,
                  "Render an episode of the trained policy of this `spirl train` run directory "
                  "(its config.pbtxt and agent.spirlts, on its own task)")
      ->excludes("--dataset");
  app->add_option("--agent", flags->agent,
                  "With --run: agent file instead of <run>/agent.spirlts (e.g. "
                  "checkpoint.spirlts)");
  app->add_flag("--stochastic", flags->stochastic,
                "With --run: sample the policy instead of acting on its mean");
  app->add_option("--episode", flags->episode, "With --dataset: which episode (0-based)")
      ->capture_default_str();
  app->add_option("--seed", flags->seed,
                  "Scripted episode: scene and noise seed; --run: the episode's seed")
      ->capture_default_str();
  app->add_option("--action-noise", flags->action_noise, "Scripted episode: action noise std")
      ->capture_default_str();
  app->add_option("--subtasks", flags->subtasks,
                  "Scripted episode: comma-separated plan (microwave, kettle, burner_knob, "
                  "light_switch), rewarded in this order")
      ->capture_default_str();
  app->add_option("--frames", flags->frames, "Pictures in the filmstrip")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app->add_option("--columns", flags->columns, "Filmstrip columns")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app->add_option("--width", flags->width, "Frame width (pixels)")->capture_default_str();
  app->add_option("--height", flags->height, "Frame height (pixels)")->capture_default_str();
  app->add_option("--gif", flags->gif, "Also write an animated GIF of the episode here");
  app->add_option("--gif-stride", flags->gif_stride, "GIF: one frame every this many steps")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  return [flags] { return RunRender(*flags); };
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    render_kitchen, "render-kitchen",
    "Render a kitchen episode (dataset, scripted or a trained policy's) to a PNG filmstrip and GIF",
    47, SetupRender);

}  // namespace spirl::cli
