"""The bus command line every process takes (--lcm-url, --channel-prefix, --tick-on, --run-id),
the parser a lockstep participant's main starts from, and the reading of its config file. Pure (no LCM).
"""
from __future__ import annotations

import argparse
import os
from typing import Callable, TypeVar

from .channels import DEFAULT_LCM_URL, BusConfig
from .configfile import ConfigError
from .runid import RUN_ID_ENV, RUN_ID_MAX

T = TypeVar("T")


def run_id_argument(text: str) -> int:
    """`--run-id` (or AUVSIM_RUN_ID): a positive 63-bit integer."""
    try:
        value = int(text, 0)
    except ValueError:
        value = 0
    if not 0 < value <= RUN_ID_MAX:
        raise argparse.ArgumentTypeError(
            f"expected the run's id, an integer from 1 to 2^63-1 (from --run-id or ${RUN_ID_ENV}), got {text!r}")
    return value


def add_run_id_argument(parser) -> None:
    parser.add_argument("--run-id", type=run_id_argument, default=os.environ.get(RUN_ID_ENV) or None,
                        help=f"the run's id, stamped on acks, commands and references (default: ${RUN_ID_ENV}; "
                             f"without either, the run id of the first AUVSIM_RUN or SIM_CLOCK heard)")


def add_bus_arguments(parser, ticks: bool = True) -> None:
    """The bus options every process takes (`--tick-on` only those that tick: participants)."""
    parser.add_argument("--lcm-url", default=os.environ.get("LCM_DEFAULT_URL", DEFAULT_LCM_URL),
                        help="LCM provider URL (default: $LCM_DEFAULT_URL or %(default)s)")
    parser.add_argument("--channel-prefix", default="", help="prefix of every channel name")
    if ticks:
        parser.add_argument("--tick-on", choices=("sim_clock", "nav"), default="sim_clock",
                            help="what makes a tick: the plant's SIM_CLOCK (default), or each new AUV_NAV (real "
                                 "time without a simulation clock: a real vehicle)")
    add_run_id_argument(parser)


def participant_parser(prog: str, description: str, name: str, config_help: str):
    """The command line every lockstep participant's main starts from: --config (JSON that
    `auvsim run` writes), --name (participant name on SIM_ACK) and the bus options."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    parser.add_argument("--config", required=True, help=config_help)
    parser.add_argument("--name", default=name, help="participant name on SIM_ACK")
    add_bus_arguments(parser)
    return parser


def read_config(parser: argparse.ArgumentParser, path: str, reader: Callable[[str], T]) -> T:
    """A participant's config file (`--config`) through its process's reader: a bad file (ConfigError,
    naming the file, the key and what was expected) ends the process with exit 2 and that one line."""
    try:
        return reader(path)
    except ConfigError as e:
        parser.error(str(e))


def bus_config(args) -> BusConfig:
    """The BusConfig of parsed `add_bus_arguments` options."""
    return BusConfig(args.lcm_url, args.channel_prefix, getattr(args, "tick_on", "sim_clock"),
                     getattr(args, "run_id", None) or 0)
