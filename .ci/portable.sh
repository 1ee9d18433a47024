# Sourced (`. .ci/portable.sh`): every cargo build after it links against glibc 2.17
# (the manylinux2014 baseline: Ubuntu 14.04, Debian 8, RHEL 7 and newer), so that
# libfretting.so/.a, the FMU's binary and the programs load on the Linux users run.
# Zig is the linker (ziglang and cargo-zigbuild from PyPI, installed once into
# target/zig-venv): it links against glibc stubs of the requested version; the code
# compiled is the same. The builds land in $FRETTING_BUILD
# (target/x86_64-unknown-linux-gnu/release); a plain `cargo build` stays native.
_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
_venv=$_root/target/zig-venv
if ! "$_venv/bin/python" -c "import ziglang" 2>/dev/null || [ ! -x "$_venv/bin/cargo-zigbuild" ]; then
  python3 -m venv "$_venv" && "$_venv/bin/pip" install -q "ziglang==0.17.1" "cargo-zigbuild==0.24.1" \
    || { echo "portable.sh: could not install ziglang and cargo-zigbuild into $_venv" >&2; return 1; }
fi
_cc=$_venv/cc-x86_64-linux-gnu.2.17
cat >"$_cc.tmp" <<EOF
#!/bin/sh
# The linker cargo calls: zig cc for glibc 2.17 (written by .ci/portable.sh).
export CARGO_ZIGBUILD_ZIG_COMMAND=$_venv/bin/python
export CARGO_ZIGBUILD_ZIG_COMMAND_ARGS='-m ziglang'
exec "$_venv/bin/cargo-zigbuild" zig cc -- -g -fno-sanitize=all -target x86_64-linux-gnu.2.17 "\$@"
EOF
chmod +x "$_cc.tmp" && mv "$_cc.tmp" "$_cc"
export CARGO_BUILD_TARGET=x86_64-unknown-linux-gnu
export CARGO_TARGET_X86_64_UNKNOWN_LINUX_GNU_LINKER=$_cc
export FRETTING_BUILD=$_root/target/x86_64-unknown-linux-gnu/release
unset _root _venv _cc
