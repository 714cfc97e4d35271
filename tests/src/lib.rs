//! Integration tests that load the packaged FMUs (see tests/tests/).
