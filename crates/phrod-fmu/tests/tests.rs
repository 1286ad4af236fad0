//! The FMU entry points called as an importer calls them.
