#!/usr/bin/env python3
"""PyTorch reference for two spirl_bench benchmarks, at the same model sizes and batch.

  sac_update     BM_PriorSacUpdate/256: one full prior-regularised SAC update (SPiRL).
                 Policy and frozen prior: SkillPriorNet at the maze defaults (hidden 128,
                 prior_layers 7, nz 10): Linear(in, 128) + LeakyReLU(0.2), 6 x [Linear(128,
                 128, no bias) + BatchNorm1d + LeakyReLU(0.2)], Linear(128, 2 nz); BatchNorm in
                 eval mode (running statistics), as PolicyNet::Forward and the prior in SAC
                 use it. Policy input 20 (walls 16, velocity 2, position 2), prior input 18
                 (walls, velocity), critic input 22 + 10: two critics and two target critics
                 Linear 32-256-256-1 with LeakyReLU(0.2). Batch 256, Adam lr 3e-4, tau 5e-3,
                 gamma 0.99, skill scale 2, KL(pi || prior) from 10 reparameterised samples of
                 the pre-tanh Gaussian, clamped to [-100, 100].
                 Order (learner/sac/sac_agent.cc): policy step on min(Q0, Q1) with the critics
                 frozen, alpha step, soft target from the target critics (policy + prior on s',
                 no gradient), critic step on 0.5 MSE + 0.5 MSE, Polyak.
  pretrain_step  BM_SkillPretrainStep/128/T: one skill-pretraining step (SkillModel::Loss,
                 backward, RAdam lr 1e-3), batch 128, H = 10, nz 10, width 128, action 2,
                 prior input 18, beta 1e-2. Encoder: Linear(2, 128) -> LSTM(128) -> last h ->
                 Linear(128, 32) -> Linear(32, 20). Open-loop decoder: per step
                 Linear([previous predicted action, z] = 12 -> 128) -> LSTMCell(128) ->
                 Linear(128, 2), from zero input and state. Prior as above, BatchNorm in
                 training mode. Loss: 0.5 MSE + beta KL(q || N(0, I)) / nz + prior NLL of the
                 detached z.

Not mirrored exactly:
  * PyTorch's LSTMs have two biases (bias_ih, bias_hh), ours one combined bias; bias_hh is
    zeroed and frozen here, so the trainable parameters and the maths match (it is still
    added: 512 adds per step, nothing next to the GEMMs).
  * Ours folds the Linear in front of each LSTM into the LSTM's input weights ((W_ih W_in) u,
    an exact rewrite); this mirrors the model as written (Linear, then LSTM), which is what a
    PyTorch user (and the clvrai/spirl code) runs.
  * Random numbers differ (torch.randn vs our Rng); the data are random like the C++ bench's.
  * Optimisers are the stock torch.optim.Adam / RAdam with their defaults (per-parameter loop
    on CPU); ours applies the same update rule.
  * The C++ policy step sets the critics untrainable (no weight gradients); here their
    requires_grad is switched off for that step, which does the same.

Debian's torch calls whatever provides libblas.so.3: install libopenblas0 too (with only
libblas3, the reference BLAS, the SAC update ran ~10x slower); "blas" in the output says which.

Usage: python3 bench/pytorch_reference.py [--threads N] [--seconds S] [--json]
Exit code 77 (the "skipped" code of test drivers) when torch cannot be imported.
"""

import argparse
import json
import math
import os
import sys
import time

# Sizes of the two C++ benchmarks (bench/sac_bench.cc, bench/pretrain_bench.cc).
HIDDEN, PRIOR_LAYERS, NZ, HORIZON, ACTION_DIM = 128, 7, 10, 10, 2
PRIOR_IN, POLICY_IN, OBS_DIM = 18, 20, 22  # walls + velocity; + position; + goal
CRITIC_HIDDEN = (256, 256)
SAC_BATCH, PRETRAIN_BATCH = 256, 128
KL_SAMPLES, KL_CLAMP, SKILL_SCALE = 10, 100.0, 2.0
GAMMA, TAU, SAC_LR, PRETRAIN_LR, BETA = 0.99, 5e-3, 3e-4, 1e-3, 1e-2
LOG_STD_MIN, LOG_STD_MAX, SLOPE = -10.0, 2.0, 0.2
TARGET_DIVERGENCE, INITIAL_ALPHA = 1.0, 1.0


# Trainable parameter counts of the C++ models, from their layer shapes (nn::Linear: out x in
# weight + out bias; BatchNorm1d: gamma and beta; nn::LstmCell: 4H x in, 4H x H, one 4H bias).
def _linear(i, o, bias=True):
    return i * o + (o if bias else 0)


def _prior_net(inp):  # first layer, 6 x (no-bias Linear + BatchNorm), Gaussian head
    return (_linear(inp, HIDDEN) + (PRIOR_LAYERS - 1) * (_linear(HIDDEN, HIDDEN, False) + 2 * HIDDEN)
            + _linear(HIDDEN, 2 * NZ))


_LSTM = 4 * HIDDEN * (HIDDEN + HIDDEN + 1)
_CRITIC = _linear(OBS_DIM + NZ, 256) + _linear(256, 256) + _linear(256, 1)
OURS_PARAMS = {
    "sac_update": _prior_net(POLICY_IN) + 2 * _CRITIC + 1,  # policy, 2 critics, log alpha
    "pretrain_step": (_linear(ACTION_DIM, HIDDEN) + _LSTM + _linear(HIDDEN, 32)  # encoder
                      + _linear(32, 2 * NZ)
                      + _linear(ACTION_DIM + NZ, HIDDEN) + _LSTM + _linear(HIDDEN, ACTION_DIM)
                      + _prior_net(PRIOR_IN)),
}


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--threads", type=int, default=1, help="torch.set_num_threads (default 1)")
    p.add_argument("--seconds", type=float, default=10.0, help="timed seconds per benchmark")
    p.add_argument("--warmup", type=float, default=2.0, help="warm-up seconds per benchmark")
    p.add_argument("--json", action="store_true", help="print only one JSON line")
    return p.parse_args()


args = parse_args()
# Before importing torch: OpenBLAS (Debian's BLAS) may run its own thread pool. Left to the
# caller: OMP_WAIT_POLICY. With the default (threads spin before sleeping), --threads 2 on a
# loaded 2-core machine collapses (~40x slower than passive); recorded in the JSON.
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = str(args.threads)
try:
    import torch
    from torch import nn
except ImportError as e:
    print(f"python3-torch not installed: apt-get install python3-torch ({e})", file=sys.stderr)
    sys.exit(77)


def init_linear(layer):
    nn.init.xavier_normal_(layer.weight)  # as nn::Linear (XavierNormal, zero bias)
    if layer.bias is not None:
        nn.init.zeros_(layer.bias)
    return layer


def init_lstm(weights_ih, weights_hh, bias_ih, bias_hh):
    nn.init.xavier_normal_(weights_ih)
    nn.init.xavier_normal_(weights_hh)
    with torch.no_grad():
        bias_ih.zero_()
        bias_ih[HIDDEN:2 * HIDDEN] = 1.0  # forget gate, as nn::LstmCell
        bias_hh.zero_()
    bias_hh.requires_grad_(False)  # ours has one combined bias


class PriorNet(nn.Module):
    """SkillPriorNet: Gaussian head, BatchNorm from the second hidden layer on."""

    def __init__(self, inp):
        super().__init__()
        layers = [init_linear(nn.Linear(inp, HIDDEN)), nn.LeakyReLU(SLOPE)]
        for _ in range(PRIOR_LAYERS - 1):
            layers += [init_linear(nn.Linear(HIDDEN, HIDDEN, bias=False)), nn.BatchNorm1d(HIDDEN),
                       nn.LeakyReLU(SLOPE)]
        layers.append(init_linear(nn.Linear(HIDDEN, 2 * NZ)))
        self.net = nn.Sequential(*layers)

    def forward(self, s):
        mean, log_std = self.net(s).chunk(2, dim=-1)
        return mean, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)


def gaussian_log_prob(mean, log_std, x):  # summed over the latent dims
    w = (x - mean) * torch.exp(-log_std)
    return (-0.5 * w * w - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)


def critic_net():
    dims = (OBS_DIM + NZ,) + CRITIC_HIDDEN
    layers = []
    for a, b in zip(dims[:-1], dims[1:]):
        layers += [init_linear(nn.Linear(a, b)), nn.LeakyReLU(SLOPE)]
    layers.append(init_linear(nn.Linear(dims[-1], 1)))
    return nn.Sequential(*layers)


def trainable(*modules):
    return sum(p.numel() for m in modules for p in m.parameters() if p.requires_grad)


class PriorSac:
    """SacAgent::Update for method SPIRL with the default config."""

    def __init__(self):
        self.prior = PriorNet(PRIOR_IN).eval().requires_grad_(False)
        self.policy = PriorNet(POLICY_IN).eval()  # BatchNorm on running statistics
        with torch.no_grad():  # InitialisePolicyFromPrior: extra input columns zeroed
            for dst, src in zip(self.policy.state_dict().values(),
                                self.prior.state_dict().values()):
                if dst.shape == src.shape:
                    dst.copy_(src)
                else:
                    dst.zero_()
                    dst[:, :src.shape[1]] = src
        self.critics = [critic_net() for _ in range(2)]
        self.targets = [critic_net() for _ in range(2)]
        for c, t in zip(self.critics, self.targets):
            t.load_state_dict(c.state_dict())
            t.requires_grad_(False)
        self.log_alpha = torch.tensor([math.log(INITIAL_ALPHA)], requires_grad=True)
        self.policy_opt = torch.optim.Adam(self.policy.parameters(), lr=SAC_LR)
        self.critic_opt = torch.optim.Adam(
            [p for c in self.critics for p in c.parameters()], lr=SAC_LR)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=SAC_LR)
        self.params = trainable(self.policy, *self.critics) + 1

    @staticmethod
    def split(obs):  # obs parts: position 0:2, velocity 2:4, walls 4:20, goal 20:22
        prior_in = torch.cat([obs[:, 4:20], obs[:, 2:4]], dim=1)
        return prior_in, torch.cat([prior_in, obs[:, 0:2]], dim=1)

    def evaluate_policy(self, obs):
        prior_in, policy_in = self.split(obs)
        mean, log_std = self.policy(policy_in)
        std = log_std.exp()
        action = SKILL_SCALE * torch.tanh(mean + std * torch.randn_like(mean))
        with torch.no_grad():
            p_mean, p_log_std = self.prior(prior_in)
        kl = 0
        for _ in range(KL_SAMPLES):  # as nn::SampledKl, one draw at a time
            u = mean + std * torch.randn_like(mean)
            kl = kl + gaussian_log_prob(mean, log_std, u) - gaussian_log_prob(p_mean, p_log_std, u)
        return action, (kl / KL_SAMPLES).clamp(-KL_CLAMP, KL_CLAMP)

    @staticmethod
    def q(nets, obs, action):  # Q of each critic, 1-d over the batch
        x = torch.cat([obs, action], dim=1)
        return [n(x).squeeze(1) for n in nets]

    def update(self, obs, action, reward, next_obs, done):
        alpha = self.log_alpha.exp().item()
        # Policy on the current critics, held fixed.
        for c in self.critics:
            c.requires_grad_(False)
        self.policy_opt.zero_grad()
        pi_action, divergence = self.evaluate_policy(obs)
        min_q = torch.min(*self.q(self.critics, obs, pi_action))
        policy_loss = (alpha * divergence - min_q).mean()
        policy_loss.backward()
        for c in self.critics:
            c.requires_grad_(True)
        self.policy_opt.step()
        # Alpha towards the target divergence: d loss / d log_alpha = alpha (delta - D).
        self.alpha_opt.zero_grad()
        alpha_loss = self.log_alpha.exp() * (TARGET_DIVERGENCE - divergence.mean().detach())
        alpha_loss.sum().backward()
        self.alpha_opt.step()
        # Critics towards the soft target.
        with torch.no_grad():
            next_action, next_div = self.evaluate_policy(next_obs)
            next_q = torch.min(*self.q(self.targets, next_obs, next_action))
            y = reward + GAMMA * (1 - done) * (next_q - self.log_alpha.exp() * next_div)
        self.critic_opt.zero_grad()
        q0, q1 = self.q(self.critics, obs, action)
        critic_loss = 0.5 * nn.functional.mse_loss(q0, y) + 0.5 * nn.functional.mse_loss(q1, y)
        critic_loss.backward()
        self.critic_opt.step()
        with torch.no_grad():  # Polyak
            for c, t in zip(self.critics, self.targets):
                for p, pt in zip(c.parameters(), t.parameters()):
                    pt.mul_(1 - TAU).add_(p, alpha=TAU)
        return critic_loss.item()


class SkillModel(nn.Module):
    """SkillModel (encoder, open-loop decoder, prior) and its pretraining loss."""

    def __init__(self):
        super().__init__()
        self.enc_in = init_linear(nn.Linear(ACTION_DIM, HIDDEN))
        self.enc_lstm = nn.LSTM(HIDDEN, HIDDEN)
        l = self.enc_lstm
        init_lstm(l.weight_ih_l0, l.weight_hh_l0, l.bias_ih_l0, l.bias_hh_l0)
        self.enc_bottleneck = init_linear(nn.Linear(HIDDEN, 32))
        self.enc_head = init_linear(nn.Linear(32, 2 * NZ))
        self.dec_in = init_linear(nn.Linear(ACTION_DIM + NZ, HIDDEN))
        self.dec_lstm = nn.LSTMCell(HIDDEN, HIDDEN)
        l = self.dec_lstm
        init_lstm(l.weight_ih, l.weight_hh, l.bias_ih, l.bias_hh)
        self.dec_out = init_linear(nn.Linear(HIDDEN, ACTION_DIM))
        self.prior = PriorNet(PRIOR_IN)

    def loss(self, actions, prior_input):  # actions: H x B x action_dim
        _, (h, _) = self.enc_lstm(self.enc_in(actions))
        mean, log_std = self.enc_head(self.enc_bottleneck(h[-1])).chunk(2, dim=-1)
        log_std = log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)
        z = mean + log_std.exp() * torch.randn_like(mean)
        batch = actions.shape[1]
        prev = actions.new_zeros(batch, ACTION_DIM)
        h = c = actions.new_zeros(batch, HIDDEN)
        decoded = []
        for _ in range(HORIZON):
            h, c = self.dec_lstm(self.dec_in(torch.cat([prev, z], dim=1)), (h, c))
            prev = self.dec_out(h)
            decoded.append(prev)
        reconstruction = 0.5 * nn.functional.mse_loss(torch.stack(decoded), actions)
        kl = (0.5 * (torch.exp(2 * log_std) + mean * mean - 1) - log_std).sum(-1).mean() / NZ
        p_mean, p_log_std = self.prior(prior_input)
        prior_nll = -gaussian_log_prob(p_mean, p_log_std, z.detach()).mean()
        return reconstruction + BETA * kl + prior_nll


class Pretrain:
    def __init__(self):
        self.model = SkillModel().train()
        self.opt = torch.optim.RAdam(
            [p for p in self.model.parameters() if p.requires_grad], lr=PRETRAIN_LR)
        self.params = trainable(self.model)

    def step(self, actions, prior_input):
        self.opt.zero_grad()
        loss = self.model.loss(actions, prior_input)
        loss.backward()
        self.opt.step()
        return loss.item()


def rate(fn, warmup, seconds):
    """Calls fn repeatedly: warm-up, then a timed window; returns (calls/s wall, calls/s CPU)."""
    end = time.perf_counter() + warmup
    while time.perf_counter() < end:
        fn()
    n, start, cpu_start = 0, time.perf_counter(), time.process_time()
    while n < 3 or time.perf_counter() - start < seconds:
        fn()
        n += 1
    return n / (time.perf_counter() - start), n / (time.process_time() - cpu_start), n


def blas_info():
    """The BLAS torch was built for, and the library actually loaded (Debian's torch is built
    for the generic libblas.so.3, which the reference BLAS or OpenBLAS provides)."""
    built = "unknown"
    for part in torch.__config__.show().replace(",", "\n").split("\n"):
        if "BLAS_INFO=" in part:
            built = part.strip().split("=", 1)[1]
    torch.mm(torch.ones(64, 64), torch.ones(64, 64))  # make sure the BLAS is loaded
    with open("/proc/self/maps") as maps:
        libs = {os.path.realpath(line.split()[-1]) for line in maps
                if "blas" in os.path.basename(line.split()[-1]).lower()}
    # The implementation (libopenblas*.so) rather than the libblas.so.3 shim in front of it.
    impl = sorted(l for l in libs if "openblas" in os.path.basename(l)) or sorted(libs)
    return built + ("" if not impl else " -> " + "/".join(impl[0].split("/")[-2:]))


def main():
    torch.set_num_threads(args.threads)
    torch.manual_seed(1)
    sac, pre = PriorSac(), Pretrain()
    b = SAC_BATCH
    batch = (torch.randn(b, OBS_DIM), torch.empty(b, NZ).uniform_(-2, 2), torch.rand(b),
             torch.randn(b, OBS_DIM), torch.zeros(b))
    actions = torch.empty(HORIZON, PRETRAIN_BATCH, ACTION_DIM).uniform_(-1, 1)
    prior_input = torch.randn(PRETRAIN_BATCH, PRIOR_IN)
    sac_wall, sac_cpu, sac_n = rate(lambda: sac.update(*batch), args.warmup, args.seconds)
    pre_wall, pre_cpu, pre_n = rate(lambda: pre.step(actions, prior_input), args.warmup,
                                    args.seconds)
    result = {
        "sac_update": {"updates_per_s": sac_wall, "updates_per_cpu_s": sac_cpu,
                       "iterations": sac_n, "batch": SAC_BATCH, "params": sac.params,
                       "ours_params": OURS_PARAMS["sac_update"]},
        "pretrain_step": {"steps_per_s": pre_wall, "steps_per_cpu_s": pre_cpu,
                          "iterations": pre_n, "batch": PRETRAIN_BATCH, "params": pre.params,
                          "ours_params": OURS_PARAMS["pretrain_step"]},
        "threads": torch.get_num_threads(), "seconds": args.seconds,
        "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY", "unset"),
        "torch": torch.__version__, "blas": blas_info(),
    }
    if "openblas" not in result["blas"].lower() and "mkl" not in result["blas"].lower():
        # On stderr in both modes: a ratio against the reference BLAS is ~10x off.
        print(f"warning: PyTorch runs on {result['blas']}, not OpenBLAS/MKL (the reference "
              "BLAS?): apt-get install libopenblas0", file=sys.stderr)
    if not args.json:
        print(f"torch {torch.__version__}, BLAS {result['blas']}, {result['threads']} thread(s)")
        print(f"prior-SAC update, batch {SAC_BATCH}: {sac_wall:8.1f} updates/s "
              f"({1e3 / sac_wall:.2f} ms), {sac.params} trainable params "
              f"(C++ shapes: {OURS_PARAMS['sac_update']})")
        print(f"skill pretraining step, batch {PRETRAIN_BATCH}: {pre_wall:8.1f} steps/s "
              f"({1e3 / pre_wall:.2f} ms), {pre.params} trainable params "
              f"(C++ shapes: {OURS_PARAMS['pretrain_step']})")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
