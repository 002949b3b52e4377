"""Peer implementations that ``oculomotor bench`` compares our laws against.

Each peer lives in its own module so that importing this package needs no optional
dependency; ``oculomotor.peers.do_mpc_pursuit`` needs do-mpc (``pip install -e '.[bench]'``).
"""
