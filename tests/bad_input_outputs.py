"""Bad-input cases for outputs (tests/test_bad_input.py): an output that is, lies inside or contains an input (also
through a symlink, with --overwrite), two outputs in one path, and execute's --out/--json/--video before any write."""

# (id, arguments, needle)
OUTPUT_CASES = [
    # generate
    ("gen-out-in-q0-set", "generate --primitive reach+x --q0 {data} --out {data}/episodes.npz --overwrite", "inside the input --q0"),
    ("gen-out-is-q0", "generate --primitive reach+x --q0 {traj} --out {traj} --overwrite", "is the input --q0"),
    # plot
    ("plot-out-in-input", "plot {data} --out {data}/p.png --overwrite", "inside the input PATH"),
    ("plot-out-in-input-symlink", "plot {data_link} --out {data}/p.png --overwrite", "inside the input PATH"),
    ("plot-out-in-lerobot", "plot {lerobot} --out {lerobot}/meta/p.png --overwrite", "inside the input PATH"),
    # evaluate
    ("eval-json-in-a", "evaluate {data} {traj} --json {data}/meta.json --overwrite", "inside the input A"),
    ("eval-json-is-b", "evaluate {data} {json} --json {json} --overwrite", "is the input B"),
    ("eval-json-in-lerobot", "evaluate {traj} {lerobot} --json {lerobot}/meta/info.json --overwrite", "inside the input B"),
    # train
    ("train-out-is-data", "train {data} --out {data} --overwrite --preset tiny", "is the input DATA_DIR"),
    ("train-out-in-data", "train {data} --out {data}/r --preset tiny", "inside the input DATA_DIR"),
    ("train-out-contains-data", "train {nested_data} --out {nested} --overwrite --preset tiny", "contains the input"),
    ("train-out-is-data-symlink", "train {data_link} --out {data} --overwrite --preset tiny", "is the input DATA_DIR"),
    # sample
    ("sample-out-is-run", "sample {run} --n 2 --out {run} --overwrite", "is the input RUN_DIR"),
    ("sample-out-in-run", "sample {run} --n 2 --out {run}/config.json --overwrite", "inside the input RUN_DIR"),
    ("sample-out-in-run-npz", "sample {run} --n 2 --out {run}/s.npz --overwrite", "inside the input RUN_DIR"),
    ("sample-out-is-obs", "sample {run} --n 2 --obs data:{data} --out {data} --overwrite", "is the input --obs"),
    ("sample-out-in-obs", "sample {run} --n 2 --obs data:{data} --out {data}/episodes.npz --overwrite",
     "inside the input --obs"),
    # compose
    ("compose-out-in-run", "compose {run} {run} --n 2 --out {run}/model.safetensors --overwrite", "inside the input RUN_DIR"),
    ("compose-out-in-run-symlink", "compose {run_link} --n 2 --out {run}/c.npz --overwrite", "inside the input RUN_DIR"),
    ("compose-out-is-weights-from", "compose {run} {run} --weights-from {json} --out {json} --overwrite",
     "is the input --weights-from"),
    ("compose-out-in-obs", "compose {run} {run} --obs data:{data} --out {data}/episodes.npz --overwrite",
     "inside the input --obs"),
    # fit
    ("fit-fewshot-is-policy", "fit {run} {run} --demos {data} --include-fewshot --fewshot-out {run} --overwrite "
     "--out {out}/f.json", "is the input POLICY"),
    ("fit-out-in-policy", "fit {run} {run} --demos {data} --out {run}/config.json --overwrite", "inside the input POLICY"),
    ("fit-out-in-demos", "fit {run} {run} --demos {data} --out {data}/meta.json --overwrite", "inside the input --demos"),
    ("fit-out-is-fewshot", "fit {run} --demos {data} --include-fewshot --out {out}/f.json --fewshot-out {out}/f.json",
     "is --out"),
    # execute
    ("exec-out-in-input", "execute {data} --out {data}/episodes.npz --overwrite", "inside the input INPUT"),
    ("exec-out-in-lerobot", "execute {lerobot} --out {lerobot}/meta/e.npz --overwrite", "inside the input INPUT"),
    ("exec-json-in-input", "execute {data} --out {out}/e.npz --json {data}/meta.json --overwrite", "inside the input"),
    ("exec-json-is-out", "execute {traj} --out {out}/e.npz --json {out}/e.npz", "*.json"),
    ("exec-video-in-input", "execute {data} --out {out}/e.npz --video {data}/v.mp4", "inside the input INPUT"),
    ("exec-video-existing", "execute {traj} --out {out}/e.npz --video {mp4}", "--overwrite"),
    ("exec-video-noext", "execute {traj} --out {out}/e.npz --video {out}/noext", "*.mp4"),
    ("exec-video-dir", "execute {traj} --out {out}/e.npz --video {otherdir}", "*.mp4"),
    ("exec-video-dir-mp4", "execute {traj} --out {out}/e.npz --video {mp4dir} --overwrite", "existing directory"),
    ("exec-json-existing", "execute {traj} --out {out}/e.npz --json {json}", "--overwrite"),
    ("exec-out-over-trajectories", "execute {data} --out {traj} --overwrite", "trajectory file"),
    # export
    ("export-out-in-input", "export {data} --out {data}/l --overwrite", "inside the input INPUT"),
    ("export-out-is-input", "export {lerobot} --out {lerobot} --overwrite", "is the input INPUT"),
    ("export-out-contains-input", "export {nested_data} --out {nested} --overwrite", "contains the input INPUT"),
    ("export-out-in-lerobot", "export {lerobot} --out {lerobot}/meta/x --overwrite", "inside the input INPUT"),
    # bench
    ("bench-json-in-reproduce-dir", "bench --quick --out {out}/b.md --reproduce-dir {nested} --json {nested}/r.json",
     "inside the input --reproduce-dir"),
    ("bench-out-in-reproduce-dir", "bench --quick --out {nested}/b.md --reproduce-dir {nested}",
     "inside the input --reproduce-dir"),
]
