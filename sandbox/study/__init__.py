"""The user study: participants see, scenario by scenario, unlabeled clips of the same start
state played by different configurations (agents' movement sources, or recorded humans) and
rank them by how human-like the movement is.

A study folder (made by `mlmove study create`, invitations by `study invite`, served by
`study serve`, analysed by `study results`, exported by `study export`):

    DIR/study.json          settings and the reproducibility record, the page's texts, the
                            scenarios (contents, clip ids, window, attention clip, human trace
                            provenance) and the clip -> configuration key (never served)
    DIR/clips/<id>.html     a clip's standalone page (viser's client with the recording
                            embedded), every one of the study padded to the same size
    DIR/responses.sqlite    invitations, consent, rankings (final), clip views

Modules: create (play the rounds, cut them to one window per scenario, render), store
(study.json and the responses), app (the page and its API), stats and results (ratings and
tests), record (code and checkpoint versions), export (CSV), cli (the commands).
"""

from .store import ResponseStore, Study, StudyError

__all__ = ["ResponseStore", "Study", "StudyError"]
