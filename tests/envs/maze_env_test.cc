#include "envs/maze_env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "envs/builtin_layouts.h"
#include "envs/maze_generator.h"

namespace spirl::envs {
namespace {

std::shared_ptr<const MazeLayout> Layout(const char* text) {
  auto layout = MazeLayout::Parse(text);
  SPIRL_CHECK(layout.ok(), layout.status().ToString());
  return std::make_shared<const MazeLayout>(*layout);
}

std::unique_ptr<MazeEnv> MakeEnv(std::shared_ptr<const MazeLayout> layout,
                                 MazeEnvOptions options = {}) {
  auto env = MazeEnv::Create(std::move(layout), options);
  SPIRL_CHECK(env.ok(), env.status().ToString());
  return std::move(*env);
}

// Runs `steps` steps of seeded random actions and returns every observation.
std::vector<float> Rollout(MazeEnv& env, uint64_t seed, int steps, uint64_t action_seed) {
  std::vector<float> obs(env.observation_spec().dim);
  std::vector<float> all;
  env.Reset(seed, obs);
  all.insert(all.end(), obs.begin(), obs.end());
  std::mt19937_64 rng(action_seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int t = 0; t < steps; ++t) {
    const float action[2] = {u(rng), u(rng)};
    env.Step(action, obs);
    all.insert(all.end(), obs.begin(), obs.end());
  }
  return all;
}

TEST(MazeEnvTest, ObservationHasNamedPositionVelocityWallsAndGoalParts) {
  auto env = MakeEnv(Layout("#####\n#S.G#\n#####\n"));
  const ObsSpec& spec = env->observation_spec();
  EXPECT_EQ(spec.ToString(), "position:2,velocity:2,walls:16,goal:2");
  EXPECT_EQ(spec.dim, 22);
  EXPECT_EQ(env->action_spec().dim, 2);
  std::vector<float> obs(spec.dim);
  env->Reset(1, obs);
  EXPECT_NEAR(obs[0], 1.5, 0.1 + 1e-6);  // start cell (1, 1) centre, +-0.1 noise
  EXPECT_NEAR(obs[1], 1.5, 0.1 + 1e-6);
  EXPECT_FLOAT_EQ(obs[spec.Find("goal")->offset], 3.5f);
  EXPECT_FLOAT_EQ(obs[spec.Find("goal")->offset + 1], 1.5f);
}

TEST(MazeEnvTest, TheLocalMapIsTheOccupancyOfTheCellsAroundTheAgentsCell) {
  MazeEnvOptions options;
  options.local_map_radius = 1;
  options.reset_position_noise = 0.0;
  auto env = MakeEnv(Layout("#####\n#S..#\n#.#.#\n#..G#\n#####\n"), options);
  const ObsSpec& spec = env->observation_spec();
  EXPECT_EQ(spec.ToString(), "position:2,velocity:2,walls:16,goal:2,local_map:9");
  std::vector<float> obs(spec.dim);
  env->Reset(1, obs);  // at the start cell (row 1, col 1)
  const int at = spec.Find("local_map")->offset;
  // Rows 0..2 (y), then columns 0..2 (x): walls above and to the left, the pillar at (2, 2).
  const std::vector<float> expected = {1, 1, 1, 1, 0, 0, 1, 0, 1};
  EXPECT_EQ(std::vector<float>(obs.begin() + at, obs.begin() + at + 9), expected);
  // Outside the layout counts as wall; the view moves with the agent.
  options.local_map_radius = 2;
  auto wide = MakeEnv(Layout("#####\n#S..#\n#.#.#\n#..G#\n#####\n"), options);
  std::vector<float> wide_obs(wide->observation_spec().dim);
  wide->Reset(1, wide_obs);
  const int w = wide->observation_spec().Find("local_map")->offset;
  for (int c = 0; c < 5; ++c) EXPECT_EQ(wide_obs[w + c], 1.0f) << c;  // row -1: outside
  EXPECT_EQ(wide_obs[w + 2 * 5 + 2], 0.0f);                           // the agent's own cell
  EXPECT_EQ(wide_obs[w + 4 * 5 + 4], 0.0f);                           // (3, 3): the goal cell
  // Without the option the observation is as before.
  auto plain = MakeEnv(Layout("#####\n#S..#\n#.#.#\n#..G#\n#####\n"));
  EXPECT_EQ(plain->observation_spec().Find("local_map"), nullptr);
}

TEST(MazeEnvTest, SameSeedGivesTheSameTrajectory) {
  auto layout = std::make_shared<const MazeLayout>(*BuiltinLayout("demo"));
  auto a = MakeEnv(layout);
  auto b = MakeEnv(layout);
  EXPECT_EQ(Rollout(*a, 7, 300, 99), Rollout(*b, 7, 300, 99));
  EXPECT_EQ(Rollout(*a, 7, 300, 99), Rollout(*a, 7, 300, 99));  // reset really resets
  EXPECT_NE(Rollout(*a, 7, 50, 99), Rollout(*a, 8, 50, 99));
}

TEST(MazeEnvTest, CannotCopyAnotherScenesStateAndSaysSo) {
  auto layout = std::make_shared<const MazeLayout>(*BuiltinLayout("demo"));
  auto a = MakeEnv(layout);
  auto b = MakeEnv(layout);
  const Status s = b->CopyStateFrom(*a);
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition) << s.ToString();
  EXPECT_NE(s.message().find("cannot copy"), std::string::npos);
}

TEST(MazeEnvTest, LocalWallPhysicsMatchesTheFullWallModel) {
  MazeGeneratorOptions maze;
  maze.rows = maze.cols = 12;
  auto layout = std::make_shared<const MazeLayout>(*GenerateMaze(maze, 3));
  MazeEnvOptions local_options, full_options;
  full_options.physics = WallPhysics::kFull;
  auto local = MakeEnv(layout, local_options);
  auto full = MakeEnv(layout, full_options);
  EXPECT_EQ(full->model()->ngeom, 1 + (layout->rows() * layout->cols() - layout->CountFree()));
  const std::vector<float> a = Rollout(*local, 5, 1000, 17);
  const std::vector<float> b = Rollout(*full, 5, 1000, 17);
  EXPECT_EQ(local->wall_breaches() + full->wall_breaches(), 0);  // contact alone held them
  ASSERT_EQ(a.size(), b.size());
  double max_diff = 0.0;
  for (size_t i = 0; i < a.size(); ++i)
    max_diff = std::max(max_diff, double(std::abs(a[i] - b[i])));
  EXPECT_LT(max_diff, 1e-3);
}

TEST(MazeEnvTest, BallStaysInsideTheMazeUnderFullThrottleActions) {
  auto env = MakeEnv(Layout("#####\n#S..#\n#...#\n#..G#\n#####\n"));
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(3, obs);
  for (int t = 0; t < 2000; ++t) {
    const float push = (t / 150) % 2 ? 1.0f : -1.0f;
    const float action[2] = {push, (t / 110) % 2 ? 1.0f : -1.0f};
    env->Step(action, obs);
    ASSERT_GT(obs[0], 1.0f - 0.05f);
    ASSERT_LT(obs[0], 4.0f + 0.05f);
    ASSERT_GT(obs[1], 1.0f - 0.05f);
    ASSERT_LT(obs[1], 4.0f + 0.05f);
  }
}

TEST(MazeEnvTest, BallDoesNotTunnelThroughTheEndOfALongCorridorAtFullThrottle) {
  // 38 free cells in a row: full throttle reaches ~36 cells/s before the end wall at x = 39.
  const std::string row = "#S" + std::string(36, '.') + "G#";
  const std::string wall(row.size(), '#');
  auto layout = std::make_shared<const MazeLayout>(
      *MazeLayout::Parse(wall + "\n" + row + "\n" + wall + "\n"));
  auto env = MakeEnv(layout);
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  double fastest = 0.0;
  for (int t = 0; t < 1000; ++t) {
    const float action[2] = {1.0f, 0.0f};
    env->Step(action, obs);
    fastest = std::max(fastest, env->vx());
    ASSERT_LT(env->x(), 39.5) << "step " << t;  // never past the middle of the end wall
  }
  EXPECT_GT(fastest, 30.0);
  EXPECT_NEAR(env->x(), 38.9, 0.01);  // resting against the wall: face at 39, radius 0.1
}

TEST(MazeEnvTest, BallDoesNotLeaveTheMazeThroughACornerWhileSlidingAlongAWall) {
  // A trained policy found this: full throttle up a long corridor while pressed against its
  // side wall, into the end wall (it left rooms:42x42:306 so, issue #19). MuJoCo resolves the
  // centre's entry into the end wall along the nearer side face and lets the ball fly on;
  // the environment must stop it. For both wall models, corridor widths and sides, the
  // centre stays in the free cells at every step, and the ball rests against the end wall.
  int64_t breaches = 0;
  for (const WallPhysics physics : {WallPhysics::kLocal, WallPhysics::kFull}) {
    for (const int width : {1, 3}) {
      for (const float side : {-1.0f, 1.0f}) {
        std::string text = "#" + std::string(width, '#') + "#\n";
        for (int r = 0; r < 38; ++r) text += "#" + std::string(width, '.') + "#\n";
        text += "#" + std::string(width, '#') + "#\n";
        text[width + 4] = 'S';                          // first free cell of row 1
        text[text.size() - 2 * (width + 3) + 1] = 'G';  // first free cell of the last free row
        auto layout = Layout(text.c_str());
        MazeEnvOptions options;
        options.physics = physics;
        auto env = MakeEnv(layout, options);
        std::vector<float> obs(env->observation_spec().dim);
        env->Reset(0, obs);
        for (int t = 0; t < 300; ++t) {
          // Row r of the text spans y in [r, r + 1): +1 drives the ball to the rows parsed last.
          const float action[2] = {side, 1.0f};
          env->Step(action, obs);
          const GridCell cell{static_cast<int>(std::floor(env->y())),
                              static_cast<int>(std::floor(env->x()))};
          ASSERT_FALSE(layout->IsWall(cell)) << "width " << width << " side " << side << " step "
                                             << t << ": ball at " << env->x() << ", " << env->y();
          ASSERT_EQ(obs[0], static_cast<float>(env->x()));
          ASSERT_EQ(obs[1], static_cast<float>(env->y()));
        }
        EXPECT_NEAR(env->y(), 39.0 - kMazeBallRadius, 0.01) << "width " << width;
        breaches += env->wall_breaches();
      }
    }
  }
  EXPECT_GT(breaches, 0);  // the case arises (and is undone), or this test shows nothing
}

TEST(MazeEnvTest, RewardsEveryStepWithinTheGoalRadiusWithoutEarlyTermination) {
  MazeEnvOptions options;
  options.episode_length = 120;
  options.goal_radius = 1.0;
  options.reset_position_noise = 0.0;
  options.reset_velocity_noise = 0.0;
  auto env = MakeEnv(Layout("######\n#S..G#\n######\n"), options);  // start (1,1), goal (1,4)
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  bool entered = false;
  StepResult last;
  for (int t = 0; t < 120; ++t) {
    const float action[2] = {t < 20 ? 1.0f : 0.0f, 0.0f};
    last = env->Step(action, obs);
    const double distance = std::hypot(obs[0] - 4.5, obs[1] - 1.5);
    EXPECT_EQ(last.reward, distance <= 1.0 ? 1.0f : 0.0f) << "step " << t;
    EXPECT_EQ(last.info.at_goal, distance <= 1.0);
    entered = entered || distance <= 1.0;
    EXPECT_EQ(last.info.success, entered);
    EXPECT_EQ(last.done, t == 119);
    EXPECT_EQ(last.info.step, t + 1);
  }
  EXPECT_TRUE(entered);
  EXPECT_TRUE(last.info.truncated);
}

TEST(MazeEnvTest, SuccessStaysFalseWhenTheGoalIsNeverReached) {
  MazeEnvOptions options;
  options.episode_length = 30;
  auto env = MakeEnv(Layout("########\n#S....G#\n########\n"), options);
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  StepResult result;
  for (int t = 0; t < 30; ++t) {
    const float action[2] = {0.0f, 0.0f};
    result = env->Step(action, obs);
    EXPECT_EQ(result.reward, 0.0f);
  }
  EXPECT_TRUE(result.done);
  EXPECT_FALSE(result.info.success);
}

TEST(MazeEnvTest, ClipsActionsAndIgnoresNonFiniteValues) {
  auto env = MakeEnv(Layout("#####\n#S.G#\n#####\n"));
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  const float action[2] = {5.0f, std::nanf("")};
  env->Step(action, obs);
  EXPECT_DOUBLE_EQ(env->data()->ctrl[0], 1.0);
  EXPECT_DOUBLE_EQ(env->data()->ctrl[1], 0.0);
}

TEST(MazeEnvTest, RandomStartGoalDrawsDistinctFreeCellsFromTheSeed) {
  MazeEnvOptions options;
  options.random_start_goal = true;
  auto layout = std::make_shared<const MazeLayout>(*BuiltinLayout("demo"));
  auto env = MakeEnv(layout, options);
  std::vector<float> obs(env->observation_spec().dim);
  for (uint64_t seed = 0; seed < 20; ++seed) {
    env->Reset(seed, obs);
    EXPECT_NE(env->start_cell(), env->goal_cell());
    EXPECT_FALSE(layout->IsWall(env->start_cell()));
    EXPECT_FALSE(layout->IsWall(env->goal_cell()));
  }
}

TEST(MazeEnvTest, RejectsLayoutWithoutStartAndGoalAndBadOptions) {
  EXPECT_EQ(MazeEnv::Create(Layout("###\n#.#\n###\n"), {}).status().code(),
            StatusCode::kInvalidArgument);
  MazeEnvOptions bad;
  bad.episode_length = 0;
  EXPECT_EQ(MazeEnv::Create(Layout("#S.G#\n"), bad).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace spirl::envs
