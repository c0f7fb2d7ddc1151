"""The thesis-style planner recursion on the PyTorch reference CNMP, the
side-by-side counterpart of the `planner/exhaustive_*` benches.

Every expansion conditions the reference network (../shared/reference/
cnmp_torch.py, 128-wide, tp in encoder and decoder) on the state at t=0 with
the skill's one-hot task parameter and predicts the whole 200-step
trajectory, then recurses on its end state, as the thesis's listing does.

    OMP_NUM_THREADS=1 taskset -c 1 python benches/reference/torch_planner_recursion.py [DEPTH] [REFERENCE_DIR]
"""
import os, sys, time, torch
here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, sys.argv[2] if len(sys.argv) > 2 else os.path.join(here, "..", "..", "..", "shared", "reference"))
import cnmp_torch as ref
torch.set_num_threads(1)
n_a, depth = 3, int(sys.argv[1]) if len(sys.argv) > 1 else 6
d_x, d_y = 1 + n_a, 1
for dtype in (torch.float32, torch.float64):
    model = ref.CNMP(d_x, d_y).to(dtype)
    t = torch.linspace(0, 1, 200, dtype=dtype).unsqueeze(1)
    skills = [torch.eye(n_a, dtype=dtype)[i] for i in range(n_a)]
    count = [0]
    def expand(state, d):
        if d == depth: return
        for tp in skills:
            obs = torch.cat((torch.zeros(1, dtype=dtype), tp, state)).unsqueeze(0)
            q = torch.cat((t, tp.repeat(200, 1)), 1)
            out = model(obs, q)
            count[0] += 1
            mean = out[:, :d_y]
            expand(mean[-1], d + 1)
    with torch.no_grad():
        expand(torch.tensor([0.5], dtype=dtype), depth - 2)  # warm-up
        count[0] = 0
        t0 = time.perf_counter()
        expand(torch.tensor([0.5], dtype=dtype), 0)
        dt = time.perf_counter() - t0
    print(f"{dtype} depth {depth}: {count[0]} expansions, {dt*1e3:.1f} ms, {dt/count[0]*1e6:.1f} us per expansion")
