//! Status codes: every fallible call returns one. The numbers are stable; new codes are only ever appended.

/// The outcome of a call. `THERMATT_STATUS_OK` (0) is success; every other value is an error and means no output
/// was written.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum thermatt_status {
    /// Success.
    Ok = 0,
    /// A required pointer argument was NULL.
    NullPointer = 1,
    /// The caller's storage is smaller than `THERMATT_CONTEXT_SIZE`.
    StorageTooSmall = 2,
    /// The caller's storage is not aligned to `THERMATT_CONTEXT_ALIGN`.
    StorageMisaligned = 3,
    /// The context pointer does not point at an initialised context.
    NotInitialised = 4,
    /// An input number is NaN or infinite.
    NonFinite = 5,
    /// An input number is outside its valid range (e.g. A_S outside [0, 1], a negative altitude).
    OutOfRange = 6,
    /// The number of values does not match the number of sensors, or exceeds `THERMATT_MAX_SENSORS`.
    WrongSensorCount = 7,
    /// The orbit elements are inconsistent (e.g. apogee below perigee, perigee below the surface).
    BadOrbit = 8,
    /// A two-line element set failed to parse or to propagate to the epoch.
    BadTle = 9,
    /// A UTC string is malformed, or a date is outside the Sun model's range.
    BadTime = 10,
    /// The sensor normals span fewer than three dimensions.
    SensorsDoNotSpan = 11,
    /// A call came in the wrong order (e.g. solving before the orbit, the epoch, the sensors and the fluxes are
    /// set). `thermatt_status_str` names what is missing only generically; see the call's documentation.
    WrongOrder = 12,
    /// No result is available yet.
    NoResult = 13,
    /// A measured flux is negative.
    NegativeFlux = 14,
    /// The solver failed (the model was not finite at a start point).
    SolverFailed = 15,
    /// An enum argument has an unknown value.
    UnknownValue = 16,
    /// The epoch geometry is undefined (the orbit is inside the planet's reflecting radius).
    BadGeometry = 17,
    /// Too few healthy channels, or their normals do not span three dimensions; the result's exclusion codes say
    /// why channels were left out.
    NotEnoughSensors = 18,
    /// No channel has produced a flux estimate yet (the inverse solvers are warming up).
    NotReady = 19,
    /// The pipeline's configuration checksum does not match its seal (an upset changed the sensor table, orbit or
    /// solver settings). Recovery: initialise the pipeline again from the golden configuration.
    ConfigurationCorrupted = 20,
    /// A channel's state checksum does not match its seal. Recovery: initialise the pipeline again (the channels
    /// warm up afresh).
    StateCorrupted = 21,
    /// The estimate failed its self-check or its dual execution disagreed (a transient upset during the solve).
    /// Nothing was written; the next estimate may succeed.
    SelfCheckFailed = 22,
}

impl thermatt_status {
    /// A static, NUL-terminated description.
    pub const fn description(self) -> &'static core::ffi::CStr {
        match self {
            thermatt_status::Ok => c"success",
            thermatt_status::NullPointer => c"a required pointer argument was NULL",
            thermatt_status::StorageTooSmall => c"the context storage is smaller than THERMATT_CONTEXT_SIZE",
            thermatt_status::StorageMisaligned => c"the context storage is not aligned to THERMATT_CONTEXT_ALIGN",
            thermatt_status::NotInitialised => c"the context is not initialised (call thermatt_context_init)",
            thermatt_status::NonFinite => c"an input number is NaN or infinite",
            thermatt_status::OutOfRange => c"an input number is outside its valid range",
            thermatt_status::WrongSensorCount => c"the value count does not match the sensor count or the maximum",
            thermatt_status::BadOrbit => c"inconsistent orbit elements",
            thermatt_status::BadTle => c"the two-line element set failed to parse or propagate",
            thermatt_status::BadTime => c"malformed UTC string or date outside the Sun model's range",
            thermatt_status::SensorsDoNotSpan => c"the sensor normals span fewer than three dimensions",
            thermatt_status::WrongOrder => c"call made in the wrong order: set orbit, epoch, sensors and fluxes first",
            thermatt_status::NoResult => c"no result is available yet",
            thermatt_status::NegativeFlux => c"a measured flux is negative",
            thermatt_status::SolverFailed => c"the solver failed: the model was not finite",
            thermatt_status::UnknownValue => c"an enum argument has an unknown value",
            thermatt_status::BadGeometry => c"the epoch geometry is undefined (orbit inside the planet)",
            thermatt_status::NotEnoughSensors => c"too few healthy channels, or their normals do not span 3-D",
            thermatt_status::NotReady => c"no channel has a flux estimate yet (inverse solvers warming up)",
            thermatt_status::ConfigurationCorrupted => {
                c"configuration checksum mismatch (upset): initialise the pipeline again"
            }
            thermatt_status::StateCorrupted => {
                c"channel state checksum mismatch (upset): initialise the pipeline again"
            }
            thermatt_status::SelfCheckFailed => {
                c"the estimate failed its self-check or dual execution (transient upset)"
            }
        }
    }
}
