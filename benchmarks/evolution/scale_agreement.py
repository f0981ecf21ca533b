"""Do two scales' ES steps agree? The cosine between the gradient estimates that
gradient_agreement.py --save wrote for the same directions (the same SEED) at two scales (each
file's two scenario sets averaged, and set by set), and the correlation of their pair
differences; benchmarks/RESULTS.md "Session 22".

python benchmarks/evolution/scale_agreement.py A.npz B.npz
"""

import sys

import numpy as np


def cosine(a: np.ndarray, b: np.ndarray) -> float:
    return float(a @ b / np.linalg.norm(a) / np.linalg.norm(b))


def main() -> None:
    first, second = (np.load(path) for path in sys.argv[1:3])
    if first["gradients"].shape != second["gradients"].shape:
        sys.exit(f"the files' gradients differ in shape: {first['gradients'].shape} and "
                 f"{second['gradients'].shape} (the same subspace and seed are needed)")
    by_set = [cosine(a, b) for a in first["gradients"] for b in second["gradients"]]
    print(f"gradient cosine {cosine(first['gradients'].mean(0), second['gradients'].mean(0)):.3f} "
          f"(set by set {' '.join(f'{c:.3f}' for c in by_set)}), correlation of the pair "
          f"differences {np.corrcoef(first['differences'].mean(0), second['differences'].mean(0))[0, 1]:.3f}")


if __name__ == "__main__":
    main()
