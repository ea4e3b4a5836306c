"""Looking at what a run did: evaluation videos (:mod:`.video`) and the static HTML report page (:mod:`.page`)."""
