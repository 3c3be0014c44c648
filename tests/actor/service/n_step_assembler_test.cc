// NStepAssembler: the actor's n-step transitions are exactly the targets `spirl train` samples
// (TransitionRing::SampleNStep) from the same episode streams, per environment, with
// episode ends and a stopping actor handled, and every skill sent once.

#include "actor/service/n_step_assembler.h"

#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "replay/table/transition_ring.h"

namespace spirl::actor {
namespace {

constexpr int kObs = 2, kAct = 1;

// One-step transition `id` of env `env`: obs (id, env), action -id, reward 1 + id / 8,
// next_obs (id + 0.5, env).
void AppendSkill(TransitionBlock* b, int env, int id, bool done) {
  const float f = static_cast<float>(id);
  const std::vector<float> obs{f, static_cast<float>(env)};
  const std::vector<float> next{f + 0.5f, static_cast<float>(env)};
  const std::vector<float> action{-f};
  b->Append(obs, action, 1.0f + f / 8.0f, next, done, 10, static_cast<uint64_t>(100 + id), env);
}

struct Sent {
  float reward, next_obs0, done, discount;
  uint64_t version;
  uint32_t steps;
  int env;
};

// What `out` holds, by the first skill's id (obs[0]).
std::map<int, Sent> ById(const TransitionBlock& out) {
  std::map<int, Sent> m;
  for (int i = 0; i < out.size(); ++i) {
    const auto r = static_cast<size_t>(i);
    const int id = static_cast<int>(out.obs[r * kObs]);
    EXPECT_EQ(m.count(id), 0u) << "skill " << id << " sent twice";
    EXPECT_EQ(out.action[r], -static_cast<float>(id));
    m[id] = {out.reward[r],         out.next_obs[r * kObs], out.done[r], out.discount[r],
             out.policy_version[r], out.env_steps[r],       out.env[r]};
  }
  return m;
}

TEST(NStepAssemblerTest, TransitionsAreSampleNStepsTargetsOfEachEnvironmentsStream) {
  const int n = 3;
  const float gamma = 0.9f;
  // Two environments out of phase; env 0's episode ends at id 4 (inside a window), env 1's
  // at id 13. Ids are global so each one-step transition is known by its obs.
  const std::vector<std::vector<std::pair<int, bool>>> streams = {
      {{0, false}, {1, false}, {2, false}, {3, false}, {4, true}, {5, false}, {6, false}},
      {{10, false}, {11, false}, {12, false}, {13, true}, {14, false}}};
  NStepAssembler assembler(n, gamma, 2, kObs, kAct);
  TransitionBlock in(kObs, kAct), out(kObs, kAct);
  // Interleaved the way BatchedSkillRollout finishes skills: env 1 first, sometimes both.
  size_t next0 = 0, next1 = 0;
  for (int round = 0; next0 < streams[0].size() || next1 < streams[1].size(); ++round) {
    if (next1 < streams[1].size()) {
      AppendSkill(&in, 1, streams[1][next1].first, streams[1][next1].second);
      ++next1;
    }
    if (round % 2 == 0 && next0 < streams[0].size()) {
      AppendSkill(&in, 0, streams[0][next0].first, streams[0][next0].second);
      ++next0;
    }
    if (round % 3 == 0 && next0 < streams[0].size()) {
      AppendSkill(&in, 0, streams[0][next0].first, streams[0][next0].second);
      ++next0;
    }
    assembler.Add(&in, &out);
    EXPECT_EQ(in.size(), 0);
  }
  // Waiting: env 0's 5, 6 (after its done) and env 1's 14.
  EXPECT_EQ(assembler.waiting(), 3);
  const int before_flush = out.size();
  assembler.Flush(&out);
  EXPECT_EQ(assembler.waiting(), 0);
  EXPECT_EQ(out.size(), before_flush + 3);
  ASSERT_EQ(out.size(), 12);  // every skill once
  const std::map<int, Sent> sent = ById(out);

  // The reference: each env's stream in a TransitionRing, every slot's n-step target.
  for (int env = 0; env < 2; ++env) {
    replay::TransitionRing ring(100, kObs, kAct);
    for (const auto& [id, done] : streams[static_cast<size_t>(env)]) {
      const float f = static_cast<float>(id);
      const std::vector<float> obs{f, static_cast<float>(env)},
          next{f + 0.5f, static_cast<float>(env)};
      const std::vector<float> action{-f};
      ring.Insert(obs, action, 1.0f + f / 8.0f, next, done);
    }
    // Enough draws to see every slot; compare each by its id.
    nn::Rng rng(5);
    const replay::TransitionBatch b = ring.SampleNStep(400, n, gamma, &rng);
    std::map<int, bool> seen;
    for (int i = 0; i < b.size(); ++i) {
      const int id = static_cast<int>(b.obs(0, i));
      seen[id] = true;
      ASSERT_EQ(sent.count(id), 1u) << "skill " << id;
      const Sent& s = sent.at(id);
      EXPECT_EQ(s.env, env);
      EXPECT_EQ(s.reward, b.reward(0, i)) << "skill " << id;  // same sums, same order: exact
      EXPECT_EQ(s.next_obs0, b.next_obs(0, i)) << "skill " << id;
      EXPECT_EQ(s.done, b.done(0, i)) << "skill " << id;
      EXPECT_EQ(s.discount, b.discount(0, i)) << "skill " << id;
      EXPECT_EQ(s.version, static_cast<uint64_t>(100 + id));
      EXPECT_EQ(s.steps, 10u);
    }
    EXPECT_EQ(seen.size(), streams[static_cast<size_t>(env)].size());
  }
  // Spelled out for two of them: 1 took 1, 2, 3 (a full window); 3 stopped at the done 4.
  EXPECT_EQ(sent.at(1).discount, gamma * gamma * gamma);
  EXPECT_EQ(sent.at(1).next_obs0, 3.5f);
  EXPECT_EQ(sent.at(1).done, 0.0f);
  EXPECT_EQ(sent.at(3).discount, gamma * gamma);
  EXPECT_EQ(sent.at(3).next_obs0, 4.5f);
  EXPECT_EQ(sent.at(3).done, 1.0f);
  // And the flushed ones are truncated, not ended: 5 took 5 and 6, bootstrapping at 6.
  EXPECT_EQ(sent.at(5).discount, gamma * gamma);
  EXPECT_EQ(sent.at(5).next_obs0, 6.5f);
  EXPECT_EQ(sent.at(5).done, 0.0f);
  EXPECT_EQ(sent.at(14).discount, gamma);
}

TEST(NStepAssemblerTest, ATransitionLeavesOnlyOnceItsWindowIsFullOrItsEpisodeEnds) {
  NStepAssembler assembler(4, 0.5f, 1, kObs, kAct);
  TransitionBlock in(kObs, kAct), out(kObs, kAct);
  for (int id = 0; id < 3; ++id) {
    AppendSkill(&in, 0, id, false);
    assembler.Add(&in, &out);
    EXPECT_EQ(out.size(), 0) << "after skill " << id;
  }
  AppendSkill(&in, 0, 3, false);
  assembler.Add(&in, &out);
  ASSERT_EQ(out.size(), 1);
  EXPECT_EQ(out.obs[0], 0.0f);
  EXPECT_EQ(out.discount[0], 0.0625f);
  EXPECT_EQ(out.reward[0], 1.0f + 0.5f * 1.125f + 0.25f * 1.25f + 0.125f * 1.375f);
  AppendSkill(&in, 0, 4, true);  // the episode ends: 1, 2, 3 and 4 all leave
  assembler.Add(&in, &out);
  ASSERT_EQ(out.size(), 5);
  for (int i = 1; i < 5; ++i) EXPECT_EQ(out.done[static_cast<size_t>(i)], 1.0f) << i;
  EXPECT_EQ(out.discount[4], 0.5f);  // 4 alone
  EXPECT_EQ(assembler.waiting(), 0);
  // The block, cut into an insert batch, carries the discounts.
  const proto::InsertBatch batch = out.TakeBatch(5);
  ASSERT_EQ(batch.discount_size(), 5);
  EXPECT_EQ(batch.discount(0), 0.0625f);
}

TEST(NStepAssemblerDeathTest, OneStepAndKStepTransitionsDoNotShareABlock) {
  TransitionBlock block(kObs, kAct);
  AppendSkill(&block, 0, 0, false);
  const std::vector<float> obs{0, 0}, action{0};
  EXPECT_DEATH(block.Append(obs, action, 0.0f, obs, false, 1, 1, 0, 0.9f), "one-step and k-step");
}

}  // namespace
}  // namespace spirl::actor
