"""``python -m irmt.viz._server --port P``: meshcat's server on a chosen web port.

meshcat's own ``meshcat-server`` cannot be given a web port; this starts the same
``ZMQWebSocketBridge`` with one, prints ``zmq_url=...`` and ``web_url=...`` and serves until
killed. Started (and stopped) by :func:`irmt.viz.live.start_viewer`.
"""

from __future__ import annotations

import argparse
import sys


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--port", type=int, required=True)
    parser.add_argument("--host", default="127.0.0.1")
    args = parser.parse_args()
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    bridge = ZMQWebSocketBridge(host=args.host, port=args.port)
    sys.stdout.write(f"zmq_url={bridge.zmq_url}\nweb_url={bridge.web_url}\n")
    sys.stdout.flush()
    bridge.run()


if __name__ == "__main__":
    main()
