"""HDDL 1 and HDDL 2.1 front end: the reader (:mod:`.parser`) and the writer (:mod:`.writer`)."""
