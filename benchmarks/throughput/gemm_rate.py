"""One thread's float32 matrix-product rate on the learners' largest shapes (issue 20's floor).

python benchmarks/throughput/gemm_rate.py
"""
import time

import torch as th

CASES = {
    "mm [1920,286]x[286,256] (LIA critic's input layer, batch 32 x N60)": ((1920, 286), (286, 256)),
    "mm [4096,128]x[128,128] (critic hidden layer, one scoring slice)": ((4096, 128), (128, 128)),
    "mm [2250,582]x[582,128] (LIA_MAPPO value head's input layer)": ((2250, 582), (582, 128)),
    "mm [22500,64]x[64,64] (per-task actor's hidden layer, LIA_MAPPO minibatch)": ((22500, 64), (64, 64)),
    "mm [2048,2048]x[2048,2048] (large: the machine's peak)": ((2048, 2048), (2048, 2048)),
    "bmm [32,600,60]x[32,60,128] (LIA aggregate of every candidate)": ((32, 600, 60), (32, 60, 128)),
}


def rate(a: th.Tensor, b: th.Tensor, repeats: int) -> tuple[float, float]:
    """(GFLOP/s, ms) of ``a @ b`` (batched when 3-d) over ``repeats`` after a warm-up."""
    flops = 2 * a.numel() * b.shape[-1]
    for _ in range(5):
        a @ b
    start = time.perf_counter()
    for _ in range(repeats):
        a @ b
    seconds = (time.perf_counter() - start) / repeats
    return flops / seconds / 1e9, seconds * 1e3


def main() -> None:
    th.set_num_threads(1)
    print("| product | ms | GFLOP/s |\n|---|---|---|")
    for name, (left, right) in CASES.items():
        gflops, ms = rate(th.randn(*left), th.randn(*right), 20 if left[0] == 2048 else 200)
        print(f"| {name} | {ms:.2f} | {gflops:.1f} |")


if __name__ == "__main__":
    main()
