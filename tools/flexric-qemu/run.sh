#!/usr/bin/env bash
# FlexRIC's nearRT-RIC, our `isac gnb` and FlexRIC's stock KPM monitor over
# real SCTP, in a QEMU guest (the host's kernel may have no sctp module).
#
#   ISAC_FLEXRIC_BUILD=/path/to/flexric-build tools/flexric-qemu/run.sh [SCENARIO]
#
# ISAC_FLEXRIC_BUILD  a FlexRIC build made by build-flexric.sh (required).
# ISAC_BIN            the isac binary (default: target/debug/isac, built if
#                     missing).
# ISAC_QEMU_KERNEL_DEB a Debian linux-image-*-amd64 .deb to use; default:
#                     `apt-get download` of the one linux-image-amd64 names.
# ISAC_QEMU_MEM       guest memory in MiB (default 1536).
# ISAC_QEMU_ACCEL     tcg (default) or kvm.
# ISAC_GNB_SET        extra arguments for `isac gnb` (e.g. --set KEY=VALUE).
# ISAC_GNB_OFFER      kpm (default: `isac gnb --kpm-only`) or both (SM-SENS
#                     and KPM: shows the stock RIC's abort on SM-SENS).
# SCENARIO            default scenarios/paper-3uav.toml.
#
# What it does:
#   1. target/flexric-qemu/kernel: the Debian kernel and its modules,
#      unpacked (dpkg-deb -x), with depmod's modules.dep;
#   2. target/flexric-qemu/initramfs.cpio.gz: busybox (static) and the
#      modules the guest needs (virtio PCI, 9p over virtio, SCTP and their
#      dependencies); its /init mounts the host's / read-only over 9p,
#      loads them, chroots into the host tree (fresh proc, sys, dev, tmpfs
#      /tmp and /run) and runs guest.sh, then powers off;
#   3. boots it (TCG unless ISAC_QEMU_ACCEL=kvm), with the output
#      directory target/flexric-qemu/out shared read-write;
#   4. judges guest.sh's logs and prints a summary.
#
# Exits 0 when the RIC accepted our E2 Setup, stayed up, and the monitor
# printed at least one KPM indication; otherwise non-zero, naming what
# failed. Needs (Debian): qemu-system-x86 busybox-static kmod.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
work="$repo/target/flexric-qemu"
scenario=${1:-$repo/scenarios/paper-3uav.toml}
scenario=$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")
mem=${ISAC_QEMU_MEM:-1536}

fail() { echo "flexric-qemu: FAIL: $*" >&2; exit 1; }

build=${ISAC_FLEXRIC_BUILD:-}
[ -n "$build" ] || fail "set ISAC_FLEXRIC_BUILD to a FlexRIC build (tools/flexric-qemu/build-flexric.sh SRC BUILD)"
build=$(cd "$build" && pwd)
for f in examples/ric/nearRT-RIC examples/xApp/c/monitor/xapp_kpm_moni install/lib/flexric/libkpm_sm.so; do
  [ -e "$build/$f" ] || fail "$build/$f missing: build FlexRIC with build-flexric.sh"
done
# The node speaks E2SM-KPM v03.00; a build of FlexRIC's default KPM v02.03
# (which tools/flexric-check accepts) has a monitor that cannot read it.
kpm=$(sed -n 's/^KPM_VERSION:[A-Z]*=//p' "$build/CMakeCache.txt" 2>/dev/null)
[ "$kpm" = KPM_V3_00 ] || fail "$build was configured with KPM_VERSION=${kpm:-?}, not KPM_V3_00 (build it with build-flexric.sh)"
bt=$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$build/CMakeCache.txt")
[ "$bt" = Debug ] || fail "$build is a $bt build: FlexRIC's asserts are off (build it with build-flexric.sh)"
for t in qemu-system-x86_64 busybox depmod dpkg-deb; do
  command -v "$t" >/dev/null || [ -x "/sbin/$t" ] || fail "$t not found (apt-get install qemu-system-x86 busybox-static kmod)"
done
depmod=$(command -v depmod || echo /sbin/depmod)

isac=${ISAC_BIN:-$repo/target/debug/isac}
if [ ! -x "$isac" ]; then
  (cd "$repo" && cargo build -p isac-cli)
fi
isac=$(cd "$(dirname "$isac")" && pwd)/$(basename "$isac")

mkdir -p "$work"

# --- 1. kernel -------------------------------------------------------------
kdir="$work/kernel"
if ! ls "$kdir"/boot/vmlinuz-* >/dev/null 2>&1; then
  deb=${ISAC_QEMU_KERNEL_DEB:-}
  if [ -z "$deb" ]; then
    mkdir -p "$work/debs"
    # linux-image-amd64 is a metapackage: its one dependency is the image.
    img=$(apt-cache depends linux-image-amd64 | sed -n 's/^ *Depends: \(linux-image-[0-9].*-amd64\)$/\1/p' | head -1)
    [ -n "$img" ] || fail "apt-cache names no linux-image for linux-image-amd64 (run apt-get update)"
    (cd "$work/debs" && apt-get download "$img" >/dev/null 2>&1) || fail "apt-get download $img failed"
    deb=$(ls "$work/debs/$img"_*.deb | head -1)
  fi
  rm -rf "$kdir"
  dpkg-deb -x "$deb" "$kdir"
fi
vmlinuz=$(ls "$kdir"/boot/vmlinuz-* | head -1)
kver=${vmlinuz##*/vmlinuz-}
mods="$kdir/lib/modules/$kver"
[ -f "$mods/modules.dep" ] || "$depmod" -b "$kdir" "$kver"
[ -f "$mods/kernel/net/sctp/sctp.ko" ] || fail "$kver has no sctp.ko"

# --- 2. initramfs ----------------------------------------------------------
# The modules, each after its dependencies (from modules.dep).
declare -A seen=()
order=()
add_mod() {
  local m=$1 d
  [ -n "${seen[$m]:-}" ] && return
  seen[$m]=1
  for d in $(sed -n "s|^$m: *||p" "$mods/modules.dep"); do add_mod "$d"; done
  order+=("$m")
}
# virtio_pci: the 9p devices; 9pnet_virtio + 9p: the shares; crc32c_generic:
# the crc32c libcrc32c asks the crypto API for (no modprobe in the guest).
for m in kernel/drivers/virtio/virtio_pci.ko kernel/net/9p/9pnet_virtio.ko \
         kernel/fs/9p/9p.ko kernel/crypto/crc32c_generic.ko kernel/net/sctp/sctp.ko; do
  grep -q "^$m:" "$mods/modules.dep" || fail "$kver: $m not in modules.dep"
  add_mod "$m"
done

ird="$work/initramfs"
rm -rf "$ird"
mkdir -p "$ird"/{bin,proc,sys,dev,host,out,mods}
cp "$(command -v busybox)" "$ird/bin/busybox"
: >"$ird/mods/order"
for m in "${order[@]}"; do
  cp "$mods/$m" "$ird/mods/"
  basename "$m" >>"$ird/mods/order"
done
cat >"$ird/init" <<'INIT'
#!/bin/busybox sh
# The guest's first process: shares, modules, chroot, guest.sh, power off.
/bin/busybox --install -s /bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
for m in $(cat /mods/order); do
  insmod "/mods/$m" || echo "init: insmod $m failed"
done
opts=trans=virtio,version=9p2000.L,msize=524288
# The virtio devices may show up a moment after virtio_pci loads.
for i in $(seq 50); do
  mount -t 9p -o "$opts,ro,cache=loose" host /host 2>/dev/null && break
  sleep 0.1
done
mount -t 9p -o "$opts" out /out || { echo "init: no output share"; poweroff -f; }
script=$(sed -n 's/.*isac.script=\([^ ]*\).*/\1/p' /proc/cmdline)
mount -t proc proc /host/proc
mount -t sysfs sys /host/sys
mount -t devtmpfs dev /host/dev
mkdir -p /host/dev/pts /host/dev/shm 2>/dev/null
mount -t devpts devpts /host/dev/pts
mount -t tmpfs tmpfs /host/dev/shm
mount -t tmpfs tmpfs /host/tmp
mount -t tmpfs tmpfs /host/run
mkdir -p /host/tmp/out
mount -o bind /out /host/tmp/out
ip link set lo up
echo "init: running $script"
chroot /host /bin/bash "$script" >/out/guest.log 2>&1
echo "$?" >/out/guest.rc
sync
poweroff -f
INIT
chmod +x "$ird/init"
(cd "$ird" && find . | busybox cpio -o -H newc 2>/dev/null | gzip -1 >"$work/initramfs.cpio.gz")

# --- 3. boot ---------------------------------------------------------------
out="$work/out"
rm -rf "$out"
mkdir -p "$out"
cat >"$out/env.sh" <<ENV
ISAC_BIN='$isac'
FLEXRIC_BUILD='$build'
SCENARIO='$scenario'
GNB_SET='${ISAC_GNB_SET:-}'
GNB_OFFER='${ISAC_GNB_OFFER:-kpm}'
MONI_TIMEOUT=60
ENV

# TCG by default: on the nested-virtualisation hosts this was written on,
# /dev/kvm exists but a KVM guest stalls right after the kernel's
# decompressor (no console output at all). ISAC_QEMU_ACCEL=kvm tries it.
accel=(-accel tcg,thread=multi -cpu max)
if [ "${ISAC_QEMU_ACCEL:-tcg}" = kvm ]; then
  accel=(-enable-kvm -cpu host)
fi
echo "flexric-qemu: booting $kver (${accel[*]}), ${mem} MiB; logs in $out"
t0=$(date +%s)
timeout 600 qemu-system-x86_64 "${accel[@]}" -m "$mem" -smp 2 \
  -kernel "$vmlinuz" -initrd "$work/initramfs.cpio.gz" \
  -append "console=ttyS0 panic=-1 isac.script=$here/guest.sh" \
  -virtfs "local,path=/,mount_tag=host,security_model=none,readonly=on,multidevs=remap" \
  -virtfs "local,path=$out,mount_tag=out,security_model=none" \
  -nographic -no-reboot -monitor none -serial "file:$out/console.log" \
  || fail "qemu exited non-zero or timed out (see $out/console.log)"
secs=$(($(date +%s) - t0))

# --- 4. judge --------------------------------------------------------------
[ -f "$out/result" ] || fail "the guest ran no scenario (see $out/console.log, $out/guest.log)"
get() { sed -n "s/^$1=//p" "$out/result" | tail -1; }
setups=$(grep -c "Accepting RAN function ID" "$out/ric.log" || true)
inds=$(grep -c "KPM ind_msg latency" "$out/moni.log" || true)
isac_kpis=$(grep -o "ISAC\.[A-Za-z]*" "$out/moni.log" | sort -u | tr '\n' ' ' || true)
aborted=$(grep -m1 "Assertion .* failed\|Aborted\|core dumped" "$out/ric.log" "$out/moni.log" || true)
echo "flexric-qemu: summary (guest ran ${secs} s; timings from the scenario's start)"
echo "  SCTP in the guest:       $(get sctp)"
echo "  RIC started:             $(get ric_started) s"
echo "  E2 Setup accepted:       $(get setup_accepted)$([ "$(get setup_accepted)" = no ] || echo " s") ($setups RAN function(s) accepted)"
echo "  monitor indications:     $inds (KPIs named: ${isac_kpis:-none}), monitor exit $(get moni_rc)"
echo "  RIC alive after monitor: $(get ric_alive)"
echo "  isac gnb exit:           $(get gnb_rc)"
[ -z "$aborted" ] || echo "  abort:                   $aborted"
[ "$(get sctp)" = yes ] || fail "the guest's kernel has no SCTP"
[ -z "$aborted" ] || fail "a FlexRIC process aborted: ${aborted#"$out"/}"
[ "$(get ric_started)" != no ] || fail "nearRT-RIC did not start (see $out/ric.log)"
[ "$(get setup_accepted)" != no ] || fail "the RIC accepted no E2 Setup (see $out/ric.log, $out/gnb.log)"
[ "$(get ric_alive)" = yes ] || fail "nearRT-RIC died${aborted:+: $aborted} (see $out/ric.log)"
[ "$inds" -gt 0 ] || fail "the KPM monitor received no indication (see $out/moni.log)"
[ "$(get moni_rc)" = 0 ] || fail "the KPM monitor exited $(get moni_rc) (see $out/moni.log)"
echo "flexric-qemu: OK"
