"""``drillstring_monitor set NODE PARAM VALUE``: set a node's parameter through its
rcl_interfaces/SetParameters service (rclpy alone, no ros2 CLI).

The value is read as YAML (``250`` an integer, ``250.0`` or ``1e3`` a float, ``true`` a
bool, anything else a string; ``[1, 2]`` a list); the node's own callbacks accept or refuse
it, and their reason is printed as it is.
"""

from __future__ import annotations

import os
import re
import time

import yaml

from drillstring_sim.errors import ConfigError

_FLOAT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def parse_value(text: str):
    """A parameter value from the command line, read as YAML: bool, int, float, str, or a list of one of them."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = text
    if isinstance(value, str) and _FLOAT.match(value.strip()):
        value = float(value)  # YAML 1.1 reads 1e3 as a string
    if value is None or isinstance(value, dict):
        raise ConfigError(
            f"value {text!r}: expected a number, true/false, a string or a list, not {type(value).__name__}"
        )
    if isinstance(value, list):
        kinds = {type(v) for v in value}
        if len(kinds) > 1 or (kinds and not kinds <= {bool, int, float, str}):
            raise ConfigError(f"value {text!r}: a list must hold one kind of value (numbers, bools or strings)")
    return value


def full_name(node: str) -> str:
    return node if node.startswith("/") else "/" + node


def _find_node(ex, probe, name: str, timeout: float) -> None:
    end = time.monotonic() + timeout
    while True:
        names = {f"{ns.rstrip('/')}/{n}" for n, ns in probe.get_node_names_and_namespaces()}
        if name in names:
            return
        if time.monotonic() > end:
            ours = sorted(n for n in names if not n.startswith("/drillstring_set_"))
            raise ConfigError(
                f"node {name} not found within {timeout:g} s; on the graph: {', '.join(ours) or 'no nodes'}"
            )
        ex.spin_once(timeout_sec=0.05)


def _call(ex, client, request, timeout: float, what: str):
    if not client.wait_for_service(timeout_sec=timeout):
        raise ConfigError(f"{what}: the service {client.srv_name} did not answer within {timeout:g} s")
    future = client.call_async(request)
    ex.spin_until_future_complete(future, timeout_sec=timeout)
    if not future.done():
        raise ConfigError(f"{what}: no reply from {client.srv_name} within {timeout:g} s")
    return future.result()


def _current(ex, probe, node: str, param: str, timeout: float) -> str:
    """The parameter's value as the node holds it (``not set`` when it has none)."""
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python

    client = probe.create_client(GetParameters, f"{node}/get_parameters")
    reply = _call(ex, client, GetParameters.Request(names=[param]), timeout, node)
    if not reply.values or reply.values[0].type == 0:
        return "not set"
    return repr(parameter_value_to_python(reply.values[0]))


def set_parameter(
    node: str, param: str, text: str, rclpy_args: list[str] | None = None, timeout: float = 5.0, context=None
) -> str:
    """Set ``param`` of ``node`` to ``text`` read as YAML; the line to print. A node not found, a
    service that does not answer, or a refusal by the node is a ``ConfigError`` naming it."""
    import rclpy
    from rcl_interfaces.srv import SetParameters
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    value, name = parse_value(text), full_name(node)
    ctx = context
    if ctx is None:
        ctx = rclpy.Context()
        rclpy.init(args=rclpy_args, context=ctx)
    probe = rclpy.create_node(f"drillstring_set_{os.getpid()}", context=ctx, start_parameter_services=False)
    ex = SingleThreadedExecutor(context=ctx)
    try:
        ex.add_node(probe)
        _find_node(ex, probe, name, timeout)
        before = _current(ex, probe, name, param, timeout)
        client = probe.create_client(SetParameters, f"{name}/set_parameters")
        request = SetParameters.Request(parameters=[Parameter(param, value=value).to_parameter_msg()])
        result = _call(ex, client, request, timeout, name).results[0]
        if not result.successful:
            raise ConfigError(f"{name}: {param} = {value!r} refused: {result.reason or 'no reason given'}")
        after = _current(ex, probe, name, param, timeout)
        return f"{name}: {param} set: {before} -> {after}"
    finally:
        ex.shutdown()
        probe.destroy_node()
        if context is None:
            rclpy.try_shutdown(context=ctx)
