"""What a session's view shows, set from the page (PUT /api/sessions/<id>/view, which
validates it) or by clicking a player in the viewer. One value per session, replaced whole
on every change, so the drawing thread reads a consistent one without a lock."""

from __future__ import annotations

from dataclasses import dataclass, field

OVERLAY_TEAMS = ("CT", "T", "none")


@dataclass(frozen=True)
class ViewSettings:
    selected: str = "CT0"  # whose danger box, aim line and movement arrows are drawn
    overlay_team: str = "CT"  # whose knowledge of the enemy is drawn; "none" hides overlays
    place_labels: bool = True
    hidden_enemies: frozenset[str] = field(default_factory=frozenset)  # lines not drawn
    follow: bool = False  # the camera follows the selected player

    def as_dict(self) -> dict:
        return {
            "selected": self.selected,
            "overlay_team": self.overlay_team,
            "place_labels": self.place_labels,
            "hidden_enemies": sorted(self.hidden_enemies),
            "follow": self.follow,
        }


NO_OVERLAYS = ViewSettings(overlay_team="none")  # study clips
