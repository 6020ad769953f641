#!/usr/bin/env python3
"""llama.cpp's HTTP server (the code of its `llama-server`) from the prebuilt `xllamacpp`
wheel, started with the `llama-server` flags that scripts/llm-server.sh passes.

scripts/setup-llm.sh installs xllamacpp into its tools venv and this file, with that venv's
python as its interpreter, as `llama-server`: the OpenAI-compatible chat-completions
server on 127.0.0.1 with /health, /props and JSON-schema replies, serving a real GGUF
model, without the 6.5-minute C++ build. It runs until SIGTERM or SIGINT.
"""

import argparse
import signal
import sys
import threading


def parse(argv):
    """The subset of llama-server's flags that skylane's scripts use."""
    parser = argparse.ArgumentParser(prog="llama-server", allow_abbrev=False)
    parser.add_argument("--version", action="store_true")
    parser.add_argument("-m", "--model")
    parser.add_argument("-a", "--alias")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=8080)
    parser.add_argument("-np", "--parallel", type=int, default=1)
    parser.add_argument("-c", "--ctx-size", type=int, default=4096)
    parser.add_argument("-t", "--threads", type=int, default=2)
    parser.add_argument("-cb", "--cont-batching", action="store_true")
    parser.add_argument("--poll", type=int, default=50)
    parser.add_argument("--cache-ram", type=int, default=8192)
    parser.add_argument("-ngl", "--n-gpu-layers", "--gpu-layers", type=int, default=None)
    parser.add_argument("--no-webui", action="store_true")
    return parser.parse_args(argv)


def params(args):
    """xllamacpp's server parameters for these flags."""
    import xllamacpp

    p = xllamacpp.CommonParams()
    p.model.path = args.model
    if args.alias:
        p.model_alias = {args.alias}
    p.hostnames = [args.host]
    p.port = args.port
    p.n_parallel = args.parallel
    # llama-server's default too: the slots' requests share each forward pass.
    p.cont_batching = True
    p.n_ctx = args.ctx_size
    for cpu in (p.cpuparams, p.cpuparams_batch):
        cpu.n_threads = args.threads
        cpu.poll = args.poll
    p.cache_ram_mib = args.cache_ram
    if args.n_gpu_layers is not None:
        p.n_gpu_layers = args.n_gpu_layers
    p.ui = False
    return p


def main(argv):
    args = parse(argv)
    import xllamacpp

    if args.version:
        print(f"llama-server (xllamacpp {xllamacpp.__version__})")
        return 0
    if not args.model:
        print("llama-server: --model is required", file=sys.stderr)
        return 2
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    server = xllamacpp.Server(params(args))
    print(f"llama-server: listening on {server.listening_address}", flush=True)
    while not stop.wait(1.0):
        pass
    del server
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
