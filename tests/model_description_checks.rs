//! The build (fmu-build) refuses an inconsistent modelDescription.xml with
//! a message that names the problem: fed mutated copies of the real XML.

use fmu_build as build_script;

const XML: &str = include_str!("../modelDescription.xml");

fn refused(from: &str, to: &str) -> String {
    assert!(XML.contains(from), "test setup: {from:?} not in the XML");
    match build_script::check_and_generate(&XML.replacen(from, to, 1)) {
        Ok(_) => panic!("accepted an XML with {from:?} replaced by {to:?}"),
        Err(msg) => msg,
    }
}

#[test]
fn the_real_xml_is_accepted_and_generates_the_table() {
    let code = build_script::check_and_generate(XML).expect("the shipped XML must pass");
    assert!(code.contains("pub const GUID: &str = \"{61588c91-2c8a-4da9-9de2-5a5e86ebe334}\";"));
    // The value-reference table: vr 0 is none, 1 m_A, 2 m_R …
    assert!(code.contains("= [None, Some(RealVar::m_A), Some(RealVar::m_R), Some(RealVar::c_A)"));
    assert!(code.contains("Some(RealVar::tireForce), Some(RealVar::y_road), Some(RealVar::der_y_A)"), "vr 28, 29, 30");
}

#[test]
fn start_values_are_written_as_parsed() {
    // "+2" parses as an Integer; copied as text it would not compile.
    let xml = XML.replacen(r#"<Integer start="2" min="1" max="8"/>"#, r#"<Integer start="+2" min="1" max="8"/>"#, 1);
    assert_ne!(xml, XML, "test setup: roadClass start not found");
    let code = build_script::check_and_generate(&xml).expect("start=\"+2\" is a valid Integer");
    assert!(code.contains("Self::roadClass => Some(2_i32)") && !code.contains("+2_i32"));
}

#[test]
fn inconsistencies_fail_with_a_message_naming_the_variable() {
    let cases = [
        (r#"name="m_R""#, r#"name="m_A""#, "'m_A' (index 2) has the same name"),
        (r#"valueReference="2""#, r#"valueReference="1""#, "'m_R' has valueReference 1, already used by 'm_A'"),
        (r#"unit="kg" start="45.4""#, r#"unit="lb" start="45.4""#, "'m_R' (index 2): unit 'lb' is not declared"),
        (
            r#"<Unknown index="19" dependencies="9 12 14" dependenciesKind="discrete discrete discrete"/>"#,
            "",
            "output 'tireForce' (index 19) is missing from ModelStructure/Outputs",
        ),
        (
            r#"<Unknown index="11" dependencies="11 43" dependenciesKind="fixed fixed"/>"#,
            r#"<Unknown index="3" dependencies=""/>"#,
            "lists 'c_A' (index 3), which is not an output",
        ),
        (
            r#"<Unknown index="15" dependencies="10 11 12 13 14""#,
            r#"<Unknown index="15" dependencies="1 11 12 13 14""#,
            "depends on 'm_A' (index 1)",
        ),
        (
            r#"<Real unit="kg" start="317.5" min="0"/>"#,
            r#"<Real unit="kg" min="0"/>"#,
            "'m_A' (index 1) needs a start value",
        ),
        (
            r#"<Real unit="m/s"/></ScalarVariable>"#,
            r#"<Real unit="m/s" start="0"/></ScalarVariable>"#,
            "'v_A' (index 13) must not have a start value",
        ),
        (
            r#"causality="parameter" variability="fixed""#,
            r#"causality="input" variability="fixed""#,
            "'bodyFixed' (index 8): causality=\"input\", variability=\"fixed\"",
        ),
        (
            r#"<Unknown index="19" dependencies="5 6 9 27 28 29 30 31 32 33 34 35"/>"#,
            "",
            "'tireForce' (index 19) is missing from ModelStructure/InitialUnknowns",
        ),
        // InitialUnknowns: explicit dependencies on knowns at initialization,
        // and an input only where the running dependencies reach it.
        // (Anchored on suspensionTravel, which no physical parameter reaches,
        // so a new parameter does not change these lines.)
        (
            r#"<Unknown index="17" dependencies="42 43"/>"#,
            r#"<Unknown index="17"/>"#,
            "'suspensionTravel' declares no dependencies (absent means it depends on every input",
        ),
        (
            r#"<Unknown index="17" dependencies="42 43"/>"#,
            r#"<Unknown index="17" dependencies="9"/>"#,
            "'suspensionTravel' depends on input 'y_S' (index 9), which its Outputs/Derivatives dependencies do not reach",
        ),
        (
            r#"<Unknown index="17" dependencies="42 43"/>"#,
            r#"<Unknown index="17" dependencies="11"/>"#,
            "'suspensionTravel' depends on 'y_A' (index 11), which is not known at initialization",
        ),
        (
            r#"<Unknown index="17" dependencies="42 43"/>"#,
            r#"<Unknown index="17" dependencies="42 43" dependenciesKind="tunable constant"/>"#,
            "'suspensionTravel' has dependenciesKind 'tunable' (only dependent and constant apply at initialization)",
        ),
        (
            r#"<Real unit="kg" start="317.5" min="0"/>"#,
            r#"<Real unit="kg" start="317.5" min="400"/>"#,
            "'m_A' (index 1): start = 317.5 is outside [min, max] = [400, inf]",
        ),
        (
            r#"<Real unit="kg" start="317.5" min="0"/>"#,
            r#"<Real unit="kg" start="317.5" min="0" max="-1"/>"#,
            "'m_A' (index 1): min = 0 is above max = -1",
        ),
        (
            r#"<Real unit="kg" start="317.5" min="0"/>"#,
            r#"<Real unit="kg" start="317.5" min="zero"/>"#,
            "'m_A' (index 1): min 'zero' is not a valid Real",
        ),
        (
            r#"<Integer start="0" min="0" max="7"/>"#,
            r#"<Integer start="0" min="0" max="7.5"/>"#,
            "max '7.5' is not a valid Integer",
        ),
        (r#"start="317.5""#, r#"start="heavy""#, "'m_A' (index 1): start value 'heavy' is not a valid Real"),
        (r#"guid="{61588c91-2c8a-4da9-9de2-5a5e86ebe334}""#, r#"guid="""#, "guid attribute is empty"),
        (r#"<Category name="logStatusError""#, r#"<Category name="logErrors""#, "must declare 'logStatusError'"),
    ];
    for (from, to, expected) in cases {
        let msg = refused(from, to);
        assert!(msg.starts_with("modelDescription.xml: "), "{msg}");
        assert!(msg.contains(expected), "replacing {from:?}: expected {expected:?} in {msg:?}");
    }
}
