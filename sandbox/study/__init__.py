"""The user study: participants see, scenario by scenario, unlabeled clips of the same start
state played by different configurations (agents' movement sources, or a recorded human) and
rank them by how human-like the movement is; TrueSkill turns the rankings into a rating per
configuration, and Kruskal–Wallis with Dunn's post-hoc test says which differences hold.

A study folder (made by `mlmove study create`, served by `study serve`, analysed by
`study results`):

    DIR/study.json          settings, scenarios with their clip ids, and the clip -> configuration
                            key (read by the server and the analysis; never served)
    DIR/clips/<id>.html     a clip's standalone page (what the study page embeds)
    DIR/clips/<id>.viser    the clip's viser scene recording
    DIR/responses.sqlite    the rankings, one per participant and scenario

Modules: create (render the clips), store (study.json and the responses), app (the page and
its API), results (ratings and tests), cli (the commands).
"""

from .store import ResponseStore, Study, StudyError

__all__ = ["ResponseStore", "Study", "StudyError"]
