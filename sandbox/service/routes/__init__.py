"""The service's routes, a router per resource."""

from . import clips, control, players, scenarios, sessions, viewer

ROUTERS = [r.router for r in (sessions, players, scenarios, clips, control, viewer)]
