"""Speed benchmarks (docs/design.md §8): each prints its figures and the ratio to its peer."""
