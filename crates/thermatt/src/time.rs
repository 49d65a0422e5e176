//! UTC epochs without std: calendar ↔ Julian date.
