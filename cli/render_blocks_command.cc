// `spirl render-blocks`: a filmstrip PNG (and optionally an animated GIF) of one
// block-stacking episode, rendered off-screen by MuJoCo (EGL, Mesa's software renderer):
// an episode of a dataset (from its observations, blocks drawn upright), a fresh scripted
// pick-and-place episode, or an episode of a trained policy (`--run`: a `spirl train` run
// directory's config.pbtxt and agent.spirlts, on the run's own task); the last two from
// true states, block angles included.

#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "cli/command_registry.h"
#include "collect/block_stack/block_stack_collector.h"
#include "common/dataset/dataset_reader.h"
#include "envs/block_stack/block_stack_renderer.h"
#include "envs/block_stack/gif_image.h"
#include "envs/block_stack/tower_metrics.h"
#include "envs/seeding.h"
#include "train/trained_policy.h"

namespace spirl::cli {
namespace {

struct RenderFlags {
  std::string out = "block_stack.png";
  std::string gif;
  int gif_stride = 4;
  std::string dataset;
  std::string run;
  std::string agent;
  bool stochastic = false;
  int64_t episode = 0;
  uint64_t seed = 0;
  double action_noise = 0.1;
  int blocks = 5;
  int frames = 8;
  int columns = 4;
  int width = 400;
  int height = 220;
};

// Steps 0, ..., length - 1 spread evenly over `frames` pictures (first and last included).
std::vector<int> FrameSteps(int length, int frames) {
  std::vector<int> steps;
  const int n = std::max(1, std::min(frames, length));
  for (int k = 0; k < n; ++k)
    steps.push_back(n == 1 ? 0 : static_cast<int>(int64_t(k) * (length - 1) / (n - 1)));
  return steps;
}

// `obs` starts with the block env's layout (8 gripper floats, then "blocks").
std::string Label(int step, std::span<const float> obs, int num_blocks) {
  std::vector<envs::BlockCentre> blocks(num_blocks);
  for (int i = 0; i < num_blocks; ++i) blocks[i] = {obs[9 + 3 * i], obs[10 + 3 * i]};
  const envs::TowerState tower = envs::ComputeTowerState(blocks, envs::TowerTolerances{});
  return "t = " + std::to_string(step) + "   stacked " + std::to_string(tower.stacked_blocks);
}

int Fail(int code, const std::string& message) {
  std::fprintf(stderr, "spirl render-blocks: %s\n", message.c_str());
  return code;
}

// One episode of the trained policy of flags.run on the run's task (deterministic unless
// --stochastic), seeded --seed; every low-level state is kept for the pictures.
int RenderPolicyEpisode(const RenderFlags& flags, const envs::BlockStackRenderOptions& options,
                        std::vector<envs::RgbImage>* frames,
                        std::vector<envs::RgbImage>* animation) {
  auto policy = train::TrainedPolicy::Load(flags.run, flags.agent);
  if (!policy.ok()) return Fail(kExitUsage, policy.status().ToString());
  auto* blocks = dynamic_cast<envs::BlockStackEnv*>(&(*policy)->env());
  if (blocks == nullptr) return Fail(kExitUsage, flags.run + " is not a block_stack run");
  auto renderer = envs::BlockStackRenderer::Create(blocks->model(), options);
  if (!renderer.ok()) return Fail(kExitFailure, renderer.status().ToString());
  const int nq = blocks->model()->nq;
  std::vector<std::vector<float>> observations;  // [t]: before step t, then the last one
  std::vector<std::vector<double>> states;       // the joint positions with them
  const envs::EpisodeResult episode =
      (*policy)->Play(flags.seed, flags.stochastic, [&](int, std::span<const float> obs) {
        observations.emplace_back(obs.begin(), obs.end());
        states.emplace_back(blocks->data()->qpos, blocks->data()->qpos + nq);
      });
  const int n = blocks->num_blocks();
  auto picture = [&](int t) {
    return (*renderer)->RenderQpos(states[t], Label(t, observations[t], n));
  };
  for (int t : FrameSteps(episode.length + 1, flags.frames)) frames->push_back(picture(t));
  for (int t = 0; !flags.gif.empty() && t <= episode.length; t += flags.gif_stride)
    animation->push_back(picture(t));
  std::fprintf(stderr,
               "render-blocks: %s policy episode of %d steps, return %.1f, %.2f blocks stacked at "
               "the end (at most %.2f)\n",
               flags.stochastic ? "stochastic" : "deterministic", episode.length, episode.ret,
               blocks->stacked_blocks(), blocks->max_stacked_blocks());
  return kExitOk;
}

int RunRender(const RenderFlags& flags) {
  envs::BlockStackRenderOptions render_options;
  render_options.width = flags.width;
  render_options.height = flags.height;
  std::vector<envs::RgbImage> frames, animation;
  if (!flags.dataset.empty()) {
    auto reader = dataset::DatasetReader::Open(flags.dataset);
    if (!reader.ok()) return Fail(kExitFailure, reader.status().ToString());
    const dataset::DatasetHeader& header = (*reader)->header();
    if (header.domain != "block_stack" || header.obs_dim < 11 || header.PartNameOf(8) != "blocks")
      return Fail(kExitUsage, flags.dataset + " is not a block_stack dataset");
    int num_blocks = 0;
    while (8 + 3 * num_blocks < header.obs_dim && header.PartNameOf(8 + 3 * num_blocks) == "blocks")
      ++num_blocks;
    dataset::Episode episode;
    for (int64_t k = 0; k <= flags.episode; ++k) {
      auto more = (*reader)->Next(&episode);
      if (!more.ok()) return Fail(kExitFailure, more.status().ToString());
      if (!*more)
        return Fail(kExitUsage, "the dataset has only " + std::to_string(k) + " episodes");
    }
    auto renderer = envs::BlockStackRenderer::Create(
        envs::BlockStackEnv::ModelFor(num_blocks).get(), render_options);
    if (!renderer.ok()) return Fail(kExitFailure, renderer.status().ToString());
    for (int t : FrameSteps(episode.length(), flags.frames)) {
      const auto obs = episode.observation(t, header.obs_dim);
      frames.push_back((*renderer)->RenderObservation(obs, Label(t, obs, num_blocks)));
    }
    for (int t = 0; !flags.gif.empty() && t < episode.length(); t += flags.gif_stride) {
      const auto obs = episode.observation(t, header.obs_dim);
      animation.push_back((*renderer)->RenderObservation(obs, Label(t, obs, num_blocks)));
    }
  } else if (!flags.run.empty()) {
    if (int code = RenderPolicyEpisode(flags, render_options, &frames, &animation); code != kExitOk)
      return code;
  } else {
    collect::BlockStackCollectOptions options;
    options.seed = flags.seed;
    options.policy.action_noise = flags.action_noise;
    options.env.num_blocks = flags.blocks;
    if (Status valid = collect::ValidateBlockStackCollectOptions(options); !valid.ok())
      return Fail(kExitUsage, valid.ToString());
    auto env = envs::BlockStackEnv::Create(collect::BlockStackCollectEnvOptions(options));
    if (!env.ok()) return Fail(kExitUsage, env.status().ToString());
    auto renderer = envs::BlockStackRenderer::Create((*env)->model(), render_options);
    if (!renderer.ok()) return Fail(kExitFailure, renderer.status().ToString());
    // The same episode as RunBlockStackEpisode(options, 0), recording every state.
    const collect::BlockStackEpisodeResult result =
        collect::RunBlockStackEpisode(options, 0, **env);
    const int length = result.episode.length();
    std::vector<float> obs((*env)->observation_spec().dim);
    (*env)->Reset(result.episode.seed, obs);
    std::mt19937_64 rng(envs::DeriveSeed(result.episode.seed, 1));
    collect::PickPlacePolicy policy(
        collect::PickPlacePolicy::RandomPlan(flags.blocks, options.min_tower_height,
                                             options.max_tower_height, rng),
        options.policy);
    // Every state of the episode (observation and joint positions), then the pictures.
    const int nq = (*env)->model()->nq;
    std::vector<std::vector<float>> observations;
    std::vector<std::vector<double>> states;
    for (int t = 0;; ++t) {
      observations.push_back(obs);
      states.emplace_back((*env)->data()->qpos, (*env)->data()->qpos + nq);
      if (t == length) break;
      float action[3];
      policy.Act(**env, rng, action);
      (*env)->Step(action, obs);
    }
    auto picture = [&](int t) {
      return (*renderer)->RenderQpos(states[t], Label(t, observations[t], flags.blocks));
    };
    for (int t : FrameSteps(length + 1, flags.frames)) frames.push_back(picture(t));
    for (int t = 0; !flags.gif.empty() && t <= length; t += flags.gif_stride)
      animation.push_back(picture(t));
    std::fprintf(stderr, "render-blocks: scripted episode of %d steps, %d of %d towers built\n",
                 length, result.towers_built, result.towers_attempted);
  }
  if (Status written = envs::WritePng(flags.out, envs::Filmstrip(frames, flags.columns));
      !written.ok()) {
    return Fail(kExitFailure, written.ToString());
  }
  if (!flags.gif.empty()) {
    // Control steps are 20 ms (frame_skip 10 x 2 ms): real time at every stride-th step.
    if (Status written = envs::WriteGif(flags.gif, animation, 2 * flags.gif_stride);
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
                  "Render an episode of this block_stack dataset (else a scripted episode)");
  app->add_option("--run", flags->run,
                  "Render an episode of the trained policy of this `spirl train` run directory "
                  "(its config.pbtxt and agent.spirlts, on its own task)")
      ->excludes("--dataset");
  app->add_option("--agent", flags->agent,
                  "With --run: agent file instead of <run>/agent.spirlts (e.g. "
                  "checkpoint.spirlts)");
  app->add_flag("--stochastic", flags->stochastic,
                "With --run: sample the policy instead of acting on its mean");
  app->add_option("--episode", flags->episode, "Dataset episode index")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app->add_option("--seed", flags->seed,
                  "Scripted episode: collection seed (episode 0); --run: the episode's seed")
      ->capture_default_str();
  app->add_option("--action-noise", flags->action_noise, "Scripted episode: action noise")
      ->capture_default_str();
  app->add_option("--blocks", flags->blocks, "Scripted episode: number of blocks")
      ->check(CLI::Range(2, 11))
      ->capture_default_str();
  app->add_option("--frames", flags->frames, "Pictures in the filmstrip")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app->add_option("--columns", flags->columns, "Pictures per filmstrip row")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app->add_option("--gif", flags->gif, "Also write an animated GIF of the episode here");
  app->add_option("--gif-stride", flags->gif_stride, "GIF: one picture every this many steps")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app->add_option("--width", flags->width, "Picture width (pixels)")->capture_default_str();
  app->add_option("--height", flags->height, "Picture height (pixels)")->capture_default_str();
  return [flags] { return RunRender(*flags); };
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    render_blocks, "render-blocks",
    "Filmstrip PNG / animated GIF of a block-stacking episode (MuJoCo off-screen, EGL)", 46,
    SetupRender);

}  // namespace spirl::cli
