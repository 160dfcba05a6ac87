#!/usr/bin/env bash
# The real-GPU checks of drmap in one run, for a machine with an NVIDIA GPU and no Rust (the
# workplace's device machine): accuracy against the reference on the GPU, then `drmap bench`.
#
# Prepare on the development machine, from the repository root:
#   RUSTFLAGS="-C target-cpu=x86-64-v3" cargo build --release --target-dir target/device
#   mkdir -p device && cp target/device/release/drmap device/    # `device/` is git-ignored
#   and the Vulkan loader packages in .gl/ (git-ignored), as the device README says.
# Run there with `device` and `.gl` carried:  bash scripts/device-bench.sh
# Results land in $OUT: gpu.txt, check.txt, bench.txt, bench.json. The exit status is non-zero
# if a check fails (beyond docs/accuracy.md) or the bench fails.
set -uo pipefail
out=${OUT:-out/device}
mkdir -p "$out"
bin=device/drmap
[ -x "$bin" ] || { echo "no $bin: build it as this script's header says, and carry device/"; exit 1; }
if compgen -G ".gl/*.deb" >/dev/null; then
  for f in .gl/*.deb; do dpkg -x "$f" /; done
  ldconfig
fi
ldconfig -p | grep -q libvulkan || { echo "no Vulkan loader (libvulkan): carry .gl/"; exit 1; }
nvidia=/usr/local/nvidia/share
if [ -z "${VK_DRIVER_FILES:-}" ] && [ -f "$nvidia/vulkan/icd.d/nvidia_icd.json" ]; then
  export VK_DRIVER_FILES=$nvidia/vulkan/icd.d/nvidia_icd.json
fi
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
nvidia-smi --query-gpu=name,driver_version,clocks.max.sm,memory.total --format=csv 2>&1 \
  | tee "$out/gpu.txt"
# Accuracy first (docs/accuracy.md): a GPU that computes wrong numbers fast is no result.
status=0
$bin check --preset paper --slice paper --backend gpu --index drmm,rmm,reach,drmsi 2>&1 \
  | tee "$out/check.txt" || status=1
$bin check --preset paper --slice paper --backend gpu --precision f64 --index drmm,rmm 2>&1 \
  | tee -a "$out/check.txt" || status=1
# The spatial shader (shaders/spatial.wgsl) on both URDF presets and both tasks, shoulder × elbow
# across their limits (NaN outside), the wrist bent: a coarse grid, the reference is slow there.
for arm in pa10 panda; do
  for task in position pose; do
    $bin check --preset $arm --task $task --axis q2=-100:100:41 --axis q4=-175:175:41 --set q6=40 \
      --backend gpu --index drmm,rmm,drmsi 2>&1 | tee -a "$out/check.txt" || status=1
    $bin check --preset $arm --task $task --axis q2=-100:100:41 --axis q4=-175:175:41 --set q6=40 \
      --backend gpu --precision f64 --index drmm,rmm 2>&1 | tee -a "$out/check.txt" || status=1
  done
done
# Throughput: the kernel alone (kernel column, the GPU's timestamps), compute with the readback
# (compute column) and the map end to end with its files, 1024² … 8192² and 256³ of the planar
# arm, and the spatial shapes: the DRMM of every link of the PA-10 and the Panda over q2 × q4,
# position and pose tasks, 1024² and 4096² (goal for `panda-position-*`: 2·10⁹ configurations/s
# in the kernel).
spatial=pa10-position-1024,pa10-pose-1024,panda-position-1024,panda-pose-1024
spatial=$spatial,pa10-position-4096,pa10-pose-4096,panda-position-4096,panda-pose-4096
$bin bench --backend gpu,cpu --size 1024,2048,4096,8192 --cube 256 --spatial $spatial \
  --json "$out/bench.json" 2>&1 | tee "$out/bench.txt" || status=1
exit $status
