"""Upper bounds of the planner's sizes and the worker counts, for the mission schema and the CLI options alike
`gs launch` and `gs worker` check their options before anything heavy loads)."""

# K and H past which a cycle's tensors outgrow any machine this runs on (K 2e9 asked torch for 1.4 TB); the paper's
# runs use K 1024, H 15
MAX_SAMPLES = 65536
MAX_HORIZON = 200
# worker processes, and drones one of them plans: past this many the launcher would fork without end
MAX_WORKERS = 1024
# numpy's generators refuse a negative seed and torch's one past 2**64 - 1 ("Overflow when unpacking long long");
# the benches also seed with seed + trial and seed + 7919, so 32 bits keep every derived seed in both ranges
SEED_MAX = 2**32 - 1
