//! One conformance suite for every store (issue 17): each behaviour below is one function over
//! `&mut dyn Store`, run on an SQLite file and on a database of a real PostgreSQL server (the one
//! `ANIMDB_TEST_PG` names; `.ci/postgres` starts one). Without a server the PostgreSQL half says so
//! and is skipped, unless `ANIMDB_REQUIRE_ORACLES` is set (CI).

mod common;

use animdb::db::import::{ImportOptions, import_file, save_scene};
use animdb::db::meta::{MetaEntry, Origin};
use animdb::db::postgres::PgStore;
use animdb::db::query::parse_query;
use animdb::db::{ChildRef, Held, Kind, NewObject, SqliteStore, Store, copy, export};

/// The sample library stored in `s`.
fn seeded(s: &mut dyn Store) {
    animdb::sample::seed(s).unwrap();
}

/// The sample library stored in `s`, and in an SQLite file beside it: the reference each store is
/// compared with.
fn seeded_with_reference(s: &mut dyn Store) -> (tempfile::TempDir, SqliteStore) {
    seeded(s);
    let dir = tempfile::tempdir().unwrap();
    let mut reference = SqliteStore::open(&dir.path().join("ref.db"), true).unwrap();
    seeded(&mut reference);
    (dir, reference)
}

fn names(s: &dyn Store, kind: Kind) -> Vec<String> {
    s.list(Some(kind)).unwrap().into_iter().map(|o| o.name).collect()
}

fn own(s: &dyn Store, kind: Kind, name: &str, key: &str) -> Option<String> {
    let o = s.find(Some(kind), name).unwrap()?;
    s.meta(o.id).unwrap().into_iter().find(|m| m.key == key && m.origin != Origin::Propagated).map(|m| m.text)
}

// --- The behaviours --------------------------------------------------------------------------------

fn the_sample_library_is_stored_whole(s: &mut dyn Store) {
    seeded(s);
    assert!(names(s, Kind::Scene).contains(&"Croquet".to_string()));
    assert!(names(s, Kind::Model).contains(&"dog".to_string()));
    assert!(names(s, Kind::Motion).contains(&"walking".to_string()));
    // One dog in three scenes.
    let dog = s.find(Some(Kind::Model), "dog").unwrap().unwrap();
    assert_eq!(s.load(dog.id).unwrap().parents.len(), 3);
    // Names are listed without regard to case.
    let models = names(s, Kind::Model);
    let mut sorted = models.clone();
    sorted.sort_by_key(|n| n.to_lowercase());
    assert_eq!(models, sorted);
}

fn an_import_is_stored_once_and_a_change_is_a_new_version(s: &mut dyn Store) {
    let Some(nancy) = common::nancy() else { return };
    let opts = ImportOptions { name: Some("walker".into()), ..Default::default() };
    let first = import_file(s, &nancy, &opts).unwrap();
    assert!(first.objects.iter().all(|o| o.made));
    let again = import_file(s, &nancy, &opts).unwrap();
    assert!(again.unchanged(), "the same file again stores nothing");
    let changed = ImportOptions { meta: vec![MetaEntry::text("mood", "calm", Origin::Own)], ..opts };
    import_file(s, &nancy, &changed).unwrap();
    let history = s.history(Kind::Scene, "walker").unwrap();
    assert_eq!(history.iter().map(|h| (h.version, h.latest)).collect::<Vec<_>>(), [(1, false), (2, true)]);
    assert_eq!(own(s, Kind::Scene, "walker", "mood").as_deref(), Some("calm"));
}

fn what_a_scene_holds_is_carried_up_to_it(s: &mut dyn Store) {
    seeded(s);
    let croquet = s.find(Some(Kind::Scene), "Croquet").unwrap().unwrap();
    let o = s.load(croquet.id).unwrap();
    assert!(o.children.iter().any(|c| c.name == "ball1"));
    let carried: Vec<&MetaEntry> = o.meta.iter().filter(|m| m.origin == Origin::Propagated).collect();
    assert!(carried.iter().any(|m| m.key == "name" && m.text == "ball1"), "{carried:?}");
    // An attribute set on a model is carried up to every scene holding it.
    let dog = s.find(Some(Kind::Model), "dog").unwrap().unwrap();
    s.set_attribute(dog.id, "mood", Some("playful")).unwrap();
    let wagging = s.find(Some(Kind::Scene), "Dog_Wagging").unwrap().unwrap();
    let up = s.meta(wagging.id).unwrap();
    assert!(up.iter().any(|m| m.key == "mood" && m.text == "playful" && m.origin == Origin::Propagated));
    s.set_attribute(dog.id, "mood", None).unwrap();
    assert!(!s.meta(wagging.id).unwrap().iter().any(|m| m.key == "mood"));
}

/// The queries whose order and scores every store must give alike.
const QUERIES: &[&str] = &[
    "QUERY MODEL WHERE category = 'animal'",
    "QUERY MODEL WHERE category ~ 'anmal' OR size < 0.5 LIMIT 5",
    "QUERY MOTION WHERE duration > 1 AND type = 'skeletal'",
    "QUERY SCENE WHERE name ~ 'dog'",
    "QUERY MODEL",
];

/// Queries of the values [`tricky`] sets, which a query may trip on: upper case and accents, a number
/// written as text, a word list; each test an index answers, and those it does not.
const TRICKY: &[&str] = &[
    "QUERY MODEL WHERE name ~ 'dgo'",
    "QUERY MODEL WHERE name ~ 'an' LIMIT 4",
    "QUERY MODEL WHERE name ~ 'barmiad'",
    "QUERY MOTION WHERE name ~ 'walkin'",
    "QUERY MODEL WHERE category = 'ANIMAL'",
    "QUERY MODEL WHERE category LIKE 'b%'",
    "QUERY SCENE WHERE category LIKE '%o%' LIMIT 3",
    "QUERY MODEL WHERE size <= 0.092 OR joints = 17",
    "QUERY MODEL WHERE size BETWEEN 0.5 AND 2",
    "QUERY SCENE WHERE duration >= 1.5 OR category = 'sport'",
    "QUERY MODEL WHERE type != 'humanoid'",
    "QUERY MODEL WHERE size ~ 2",
    "QUERY MODEL WHERE keywords ~ 'kik'",
    "QUERY MODEL WHERE keywords ~ 'cafe'",
    "QUERY MODEL WHERE keywords = 'kick ball' OR rating > 4",
    "QUERY MODEL WHERE rating ~ 'hihg' OR rating = 4.5",
    "QUERY SCENE WHERE keywords ~ 'fetch' AND size > 1",
];

/// Values set on the sample library that a query may trip on, carried up to the scenes.
fn tricky(s: &mut dyn Store) {
    let dog = s.find(Some(Kind::Model), "dog").unwrap().unwrap().id;
    s.set_attribute(dog, "keywords", Some("Fetch, KICK, Café")).unwrap();
    s.set_attribute(dog, "rating", Some("4.5")).unwrap();
    let ball = s.find(Some(Kind::Model), "ball1").unwrap().unwrap().id;
    s.set_attribute(ball, "keywords", Some("kick ball")).unwrap();
    s.set_attribute(ball, "rating", Some("high")).unwrap();
}

fn ranked(s: &dyn Store) -> Vec<Vec<(String, String, Option<String>)>> {
    ranked_by(s, QUERIES)
}

fn ranked_by(s: &dyn Store, queries: &[&str]) -> Vec<Vec<(String, String, Option<String>)>> {
    queries
        .iter()
        .map(|q| {
            let hits = s.query(&parse_query(q).unwrap()).unwrap();
            hits.into_iter().map(|h| (h.object.name, format!("{:.9}", h.score), h.scene)).collect()
        })
        .collect()
}

fn ranked_queries_give_the_sqlite_store_s_order_and_scores(s: &mut dyn Store) {
    let (_dir, mut reference) = seeded_with_reference(s);
    tricky(s);
    tricky(&mut reference);
    let every: Vec<&str> = QUERIES.iter().chain(TRICKY).copied().collect();
    let (got, want) = (ranked_by(s, &every), ranked_by(&reference, &every));
    for (k, q) in every.iter().enumerate() {
        assert_eq!(got[k], want[k], "{q}");
        assert!(!got[k].is_empty(), "{q} finds something");
    }
    assert!(!got[0].is_empty());
    // Weights change the order on every store alike.
    s.set_weight("category", 5.0).unwrap();
    reference.set_weight("category", 5.0).unwrap();
    assert_eq!(ranked(s), ranked(&reference));
}

/// What every stored object holds, without what differs between two libraries stored alike (ids,
/// times): its graph's rows, channels, metadata in its order, what it contains and where.
fn contents(s: &dyn Store) -> serde_json::Value {
    let mut out = Vec::new();
    for o in s.list(None).unwrap() {
        let mut object = serde_json::to_value(s.load(o.id).unwrap()).unwrap();
        let names = |v: &serde_json::Value| -> Vec<serde_json::Value> {
            v.as_array().unwrap().iter().map(|i| i["name"].clone()).collect()
        };
        let (children, parents) = (names(&object["children"]), names(&object["parents"]));
        object["info"] = serde_json::json!([o.kind, o.name, o.version, o.latest]);
        object["children"] = children.into();
        object["parents"] = parents.into();
        out.push(object);
    }
    out.into()
}

fn every_object_holds_what_it_holds_on_the_sqlite_store(s: &mut dyn Store) {
    let (_dir, mut reference) = seeded_with_reference(s);
    // A scene of a new version over models stored before, and an attribute carried up.
    for s in [&mut *s, &mut reference as &mut dyn Store] {
        let (read, scene) = croquet_marked(s, "again");
        save_scene(s, "Croquet", &scene, None, Some(read)).unwrap();
        let dog = s.find(Some(Kind::Model), "dog").unwrap().unwrap();
        s.set_attribute(dog.id, "mood", Some("playful")).unwrap();
    }
    assert_eq!(contents(s), contents(&reference));
}

/// A model of an empty Group, holding `children`.
fn empty_model(name: &str, children: Vec<(ChildRef, Option<String>)>) -> NewObject {
    NewObject {
        kind: Kind::Model,
        name: name.into(),
        vrml: "#VRML V2.0 utf8\nGroup { }\n".into(),
        nodes: Default::default(),
        channels: Vec::new(),
        meta: Vec::new(),
        children,
    }
}

/// One line of a listing: kind, name, version and the values shown.
type Listed = (String, String, u32, Vec<(String, String)>);

/// A listing as `ls` shows it: each newest object with its own or derived listed values.
fn listed(s: &dyn Store, kind: Option<Kind>) -> Vec<Listed> {
    s.listing(kind)
        .unwrap()
        .into_iter()
        .map(|(o, m)| {
            let m = m.iter().map(|(k, t)| (k.to_string(), t.to_string())).collect();
            (o.kind.as_str().to_string(), o.name, o.version, m)
        })
        .collect()
}

fn a_listing_is_the_sqlite_store_s_and_shows_no_carried_value(s: &mut dyn Store) {
    let (_dir, mut reference) = seeded_with_reference(s);
    // A value given to a model is carried up into its scenes, where a listing does not show it.
    for s in [&mut *s, &mut reference as &mut dyn Store] {
        let dog = s.find(Some(Kind::Model), "dog").unwrap().unwrap();
        s.set_attribute(dog.id, "category", Some("pet")).unwrap();
    }
    for kind in [None, Some(Kind::Scene), Some(Kind::Model), Some(Kind::Motion)] {
        assert_eq!(listed(s, kind), listed(&reference, kind), "{kind:?}");
    }
    let all = listed(s, None);
    let dog = all.iter().find(|o| o.1 == "dog").unwrap();
    assert!(dog.3.contains(&("category".into(), "pet".into())), "{dog:?}");
    let scene = all.iter().find(|o| o.0 == "scene").unwrap();
    assert!(scene.3.iter().any(|(k, v)| k == "type" && v == "scene"), "{scene:?}");
    assert!(!scene.3.iter().any(|(_, v)| v == "pet"), "{scene:?}");
}

/// What a listing shows of each object is what its own and derived metadata say (the rows first
/// stored of each listed key), after every kind of write: stored with the object, a listed value
/// given, changed and taken away, a scene stored again over its models.
fn a_listing_shows_what_each_object_s_metadata_says(s: &mut dyn Store) {
    seeded(s);
    let said = |s: &dyn Store| {
        for (o, shown) in s.listing(None).unwrap() {
            let meta = s.own_meta(o.id).unwrap();
            assert_eq!(shown, animdb::db::meta::Shown::of(&meta), "{} {}", o.kind.as_str(), o.name);
        }
    };
    said(s);
    let dog = s.find(Some(Kind::Model), "dog").unwrap().unwrap().id;
    s.set_attribute(dog, "category", Some("pet\u{1f}=odd")).unwrap();
    said(s);
    s.set_attribute(dog, "category", Some("animal")).unwrap();
    s.set_attribute(dog, "keywords", Some("tail")).unwrap();
    said(s);
    s.set_attribute(dog, "category", None).unwrap();
    said(s);
    let (read, scene) = croquet_marked(s, "again");
    save_scene(s, "Croquet", &scene, None, Some(read)).unwrap();
    said(s);
    let listed = s.listing(Some(Kind::Model)).unwrap();
    let dog = &listed.iter().find(|(o, _)| o.name == "dog").unwrap().1;
    assert!(!dog.iter().any(|(k, _)| k == "category"), "{dog:?}");
}

/// The names a typed word may complete to: those of the newest objects that start so regardless of
/// case, the first few in a listing's order, and how many in all; `%`, `_` and `\\` are a name's own.
fn names_starting_so_are_found_and_counted(s: &mut dyn Store) {
    seeded(s);
    let odd = ["50%_off", "50x_off", "a\\b", "DOGGY"];
    s.put_batch(odd.iter().map(|n| empty_model(n, Vec::new())).collect()).unwrap();
    let everything: Vec<String> = s.list(None).unwrap().into_iter().map(|o| o.name).collect();
    for prefix in ["dog", "DOG", "Dog_k", "50%", "50x", "a\\", "nothing", "M"] {
        let low = prefix.to_ascii_lowercase();
        let want: Vec<&String> = everything.iter().filter(|n| n.to_ascii_lowercase().starts_with(&low)).collect();
        let (first, all) = s.names_starting(prefix, 3).unwrap();
        assert!(first.len() <= 3 && first.len() == want.len().min(3), "{prefix}: {first:?} of {want:?}");
        assert!(first.iter().all(|n| want.contains(&n)), "{prefix}: {first:?} of {want:?}");
        assert_eq!(all, want.len(), "{prefix}: {want:?}");
        let (every, _) = s.names_starting(prefix, 1000).unwrap();
        let mut sorted = every.clone();
        sorted.sort();
        let mut wanted: Vec<String> = want.iter().map(|n| n.to_string()).collect();
        wanted.sort();
        assert_eq!(sorted, wanted, "{prefix}");
    }
    let (dogs, _) = s.names_starting("dog", 1000).unwrap();
    assert!(dogs.iter().any(|n| n == "dog") && dogs.iter().any(|n| n == "DOGGY"), "{dogs:?}");
}

fn remove_takes_every_version(s: &mut dyn Store) {
    seeded(s);
    let n = s.remove(Some(Kind::Scene), "Tennis").unwrap();
    assert_eq!(n, 1);
    assert!(s.find(Some(Kind::Scene), "Tennis").unwrap().is_none());
    assert!(s.find(Some(Kind::Model), "court").unwrap().is_some(), "what it held stays");
}

fn an_export_reads_back_as_the_stored_scene(s: &mut dyn Store) {
    seeded(s);
    let walking = s.find(Some(Kind::Motion), "walking").unwrap().unwrap();
    let scene = export::assemble(s, walking.id).unwrap();
    let text = animdb::vrml::write(&scene);
    let back = animdb::vrml::read_str(&text).unwrap();
    assert_eq!(animdb::vrml::write(&back.scene), text);
    assert!(!animdb::scene::motion::motions(&back.scene).is_empty(), "the motion plays on its model");
}

fn a_saved_scene_is_stored_in_one_transaction(s: &mut dyn Store) {
    seeded(s);
    // The session saves through `save_scene`: all of its objects, or none.
    let croquet = s_find_scene(s, "Croquet");
    let scene = export::assemble(s, croquet).unwrap();
    let before = s.list(None).unwrap().len();
    save_scene(s, "croquet_copy", &scene, None, None).unwrap();
    assert_eq!(s.list(None).unwrap().len(), before + 1, "a new scene; its models are the same objects");
    // A batch that fails part way (its second object names a container's child that comes after
    // it) leaves nothing of the first behind.
    let batch =
        vec![empty_model("half_first", Vec::new()), empty_model("half_second", vec![(ChildRef::Batch(5), None)])];
    assert!(s.put_batch(batch).is_err());
    assert!(s.find(None, "half_first").unwrap().is_none(), "the batch's first object was kept");
    assert_eq!(s.list(None).unwrap().len(), before + 1);
}

/// An object's outline is its source without the VRML: who it is, its channels, what it holds and
/// what holds it, for a scene, a model in three scenes and a motion on a model.
fn an_outline_is_the_source_without_its_vrml(s: &mut dyn Store) {
    seeded(s);
    for (kind, name) in [(Kind::Scene, "Croquet"), (Kind::Model, "dog"), (Kind::Motion, "walking")] {
        let id = s.find(Some(kind), name).unwrap().unwrap().id;
        let (outline, source) = (s.outline(id, Held::All).unwrap(), s.source(id).unwrap());
        assert_eq!(outline.info, source.info, "{name}");
        assert_eq!(outline.channels, source.channels, "{name}");
        assert_eq!(outline.children, source.children, "{name}");
        assert_eq!(outline.held, source.children.len(), "{name}");
        assert_eq!(outline.parents, source.parents, "{name}");
        assert!(!source.vrml.is_empty(), "{name}");
        assert!(!outline.children.is_empty() || !outline.parents.is_empty(), "{name} holds or is held");
        // The first few it holds, in the order they were stored, and how many in all.
        let brief = s.outline(id, Held::First(2)).unwrap();
        let mut stored = source.children.clone();
        stored.sort_by_key(|c| c.id.0);
        stored.truncate(2);
        assert_eq!(brief.children, stored, "{name}");
        assert_eq!((brief.held, &brief.parents, &brief.info), (outline.held, &outline.parents, &outline.info));
    }
    assert!(s.outline(animdb::db::ObjectId(1 << 40), Held::All).is_err(), "no such object");
}

/// A value of many kilobytes that does not compress (a long description) is stored and read back
/// whole, listed and found, as any other.
fn a_long_value_is_stored_whole(s: &mut dyn Store) {
    seeded(s);
    // Hexadecimal of a simple generator: 12 kB that compresses little.
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let long: String = (0..1500)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            format!("{:08x}", x as u32)
        })
        .collect();
    let dog = s.find(Some(Kind::Model), "dog").unwrap().unwrap().id;
    s.set_attribute(dog, "category", Some(&long)).unwrap();
    s.set_attribute(dog, "keywords", Some(&long)).unwrap();
    assert_eq!(own(s, Kind::Model, "dog", "keywords").as_deref(), Some(long.as_str()));
    let listed = s.listing(Some(Kind::Model)).unwrap();
    let shown = &listed.iter().find(|(o, _)| o.name == "dog").unwrap().1;
    assert!(shown.iter().any(|(k, t)| k == "category" && t == long), "listed whole");
    let found = s.query(&parse_query(&format!("QUERY MODEL WHERE keywords = '{long}'")).unwrap()).unwrap();
    assert_eq!(found.first().map(|h| h.object.name.as_str()), Some("dog"));
}

fn s_find_scene(s: &dyn Store, name: &str) -> animdb::db::ObjectId {
    s.find(Some(Kind::Scene), name).unwrap().unwrap().id
}

// --- The stores ------------------------------------------------------------------------------------

/// A database of its own on the test server, dropped with it.
struct PgLib {
    store: Option<PgStore>,
    admin: String,
    name: String,
}

impl Drop for PgLib {
    fn drop(&mut self) {
        self.store = None;
        if let Ok(mut c) = postgres::Client::connect(&self.admin, postgres::NoTls) {
            let _ = c.batch_execute(&format!("DROP DATABASE IF EXISTS {} WITH (FORCE)", self.name));
        }
    }
}

fn pg_lib() -> Option<PgLib> {
    let admin = common::pg::server()?;
    let name = common::pg::fresh_database(&admin);
    let url = common::pg::url_of(&admin, &name);
    let store = PgStore::open(&url).unwrap_or_else(|e| panic!("{e}"));
    Some(PgLib { store: Some(store), admin, name })
}

macro_rules! on_every_store {
    ($($behaviour:ident),* $(,)?) => {
        mod sqlite {
            $(
                #[test]
                fn $behaviour() {
                    let dir = tempfile::tempdir().unwrap();
                    let mut s = animdb::db::SqliteStore::open(&dir.path().join("lib.db"), true).unwrap();
                    super::$behaviour(&mut s);
                }
            )*
        }
        mod postgresql {
            $(
                #[test]
                fn $behaviour() {
                    let Some(mut lib) = super::pg_lib() else { return };
                    super::$behaviour(lib.store.as_mut().unwrap());
                }
            )*
        }
    };
}

on_every_store!(
    the_sample_library_is_stored_whole,
    an_import_is_stored_once_and_a_change_is_a_new_version,
    what_a_scene_holds_is_carried_up_to_it,
    ranked_queries_give_the_sqlite_store_s_order_and_scores,
    every_object_holds_what_it_holds_on_the_sqlite_store,
    a_listing_is_the_sqlite_store_s_and_shows_no_carried_value,
    a_listing_shows_what_each_object_s_metadata_says,
    names_starting_so_are_found_and_counted,
    remove_takes_every_version,
    an_outline_is_the_source_without_its_vrml,
    a_long_value_is_stored_whole,
    an_export_reads_back_as_the_stored_scene,
    a_saved_scene_is_stored_in_one_transaction,
    a_copy_into_a_library_that_holds_objects_is_refused_and_changes_nothing,
    a_restore_that_fails_part_way_leaves_the_library_as_it_was,
);

// --- Connection errors a user can act on -------------------------------------------------------------

fn refused(url: &str) -> String {
    match PgStore::open(url) {
        Ok(_) => panic!("{url} opened"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_server_that_is_not_there_is_said_so() {
    let e = refused("postgres://animdb:secret@127.0.0.1:1/lib");
    assert!(e.contains("no PostgreSQL server answers there (connection refused)"), "{e}");
    assert!(e.contains("postgres://animdb@127.0.0.1:1/lib") && !e.contains("secret"), "{e}");
}

#[test]
fn a_wrong_password_a_missing_database_and_a_newer_schema_are_each_said() {
    let Some(admin) = common::pg::server() else { return };
    let wrong = admin.replacen(":animdb@", ":not-the-password@", 1);
    assert_ne!(wrong, admin, "the test server's URL has the password animdb");
    let e = refused(&wrong);
    assert!(e.contains("refused the user name or password") && !e.contains("not-the-password"), "{e}");

    let e = refused(&common::pg::url_of(&admin, "no_such_library"));
    assert!(e.contains("the server has no database no_such_library") && e.contains("createdb no_such_library"), "{e}");

    let lib = pg_lib().unwrap();
    let url = common::pg::url_of(&lib.admin, &lib.name);
    let mut c = postgres::Client::connect(&url, postgres::NoTls).unwrap();
    c.batch_execute("UPDATE animdb_schema SET version = 99").unwrap();
    let e = refused(&url);
    assert!(e.contains("schema version 99, newer than this animdb") && e.contains("upgrade animdb"), "{e}");
    // Nothing was changed by the refusal.
    let v: i64 = c.query_one("SELECT version FROM animdb_schema", &[]).unwrap().get(0);
    assert_eq!(v, 99);
}

/// A connection the server ended (a restart, an administrator) is opened again by the next read,
/// and the next write begins on the new one.
#[test]
fn a_connection_the_server_closed_is_opened_again() {
    let Some(mut lib) = pg_lib() else { return };
    let s = lib.store.as_mut().unwrap();
    seeded(s);
    let before = ranked(s);
    let mut admin = postgres::Client::connect(&lib.admin, postgres::NoTls).unwrap();
    // The pids first: a condition beside pg_terminate_backend may be weighed after it.
    let ended: Vec<i32> = admin
        .query("SELECT pid FROM pg_stat_activity WHERE datname = $1 AND backend_type = 'client backend'", &[&lib.name])
        .unwrap()
        .iter()
        .map(|r| r.get(0))
        .collect();
    assert_eq!(ended.len(), 1, "the store has one connection");
    admin.execute("SELECT pg_terminate_backend($1)", &[&ended[0]]).unwrap();
    // Gone from the server before the store is asked anything.
    while admin.query("SELECT 1 FROM pg_stat_activity WHERE pid = $1", &[&ended[0]]).unwrap().len() == 1 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // The first read after: sent again on a new connection, not failed.
    assert!(names(s, Kind::Scene).contains(&"Croquet".to_string()));
    assert_eq!(ranked(s), before);
    s.set_weight("size", 2.0).unwrap();
    assert!(s.weights().unwrap().contains(&("size".to_string(), 2.0)));
    let now: i64 = admin
        .query_one(
            "SELECT COUNT(*) FROM pg_stat_activity WHERE datname = $1 AND backend_type = 'client backend'",
            &[&lib.name],
        )
        .unwrap()
        .get(0);
    assert_eq!(now, 1, "one new connection, not one a call");
}

// --- Several writers ---------------------------------------------------------------------------------

/// Croquet as stored, with a mark of its own (a DEF name on an unnamed node): a change that makes a
/// new version.
fn croquet_marked(s: &dyn Store, mark: &str) -> (u32, animdb::Scene) {
    let read = s.find(Some(Kind::Scene), "Croquet").unwrap().unwrap();
    let mut scene = export::assemble(s, read.id).unwrap();
    let unnamed = (0..scene.nodes.len() as u32)
        .map(animdb::scene::NodeId)
        .find(|&id| scene.node(id).def.is_none())
        .expect("an unnamed node");
    scene.node_mut(unnamed).def = Some(mark.into());
    (read.version, scene)
}

fn writers_of_different_names_both_store(a: &mut dyn Store, b: &mut dyn Store) {
    seeded(a);
    let (_, scene) = croquet_marked(a, "mark");
    save_scene(a, "by_a", &scene, None, None).unwrap();
    save_scene(b, "by_b", &scene, None, None).unwrap();
    assert!(
        a.find(Some(Kind::Scene), "by_b").unwrap().is_some() && b.find(Some(Kind::Scene), "by_a").unwrap().is_some()
    );
}

fn of_two_writers_from_one_version_the_second_is_told_who_came_first(a: &mut dyn Store, b: &mut dyn Store) {
    seeded(a);
    let (read, for_a) = croquet_marked(a, "by_a");
    let (read_b, for_b) = croquet_marked(b, "by_b");
    assert_eq!(read, read_b);
    save_scene(a, "Croquet", &for_a, None, Some(read)).unwrap();
    match save_scene(b, "Croquet", &for_b, None, Some(read)) {
        Err(animdb::db::DbError::Conflict { read: r, version, by, .. }) => {
            assert_eq!((r, version), (read, read + 1));
            assert!(!by.is_empty(), "the writer who came first is named");
        }
        other => panic!("the second writer stored over the first: {:?}", other.map(|i| i.objects.len())),
    }
    let history = b.history(Kind::Scene, "Croquet").unwrap();
    assert_eq!(history.len(), 2, "nothing of the second writer's was stored");
    let newest = animdb::vrml::write(&export::assemble(b, history[1].id).unwrap());
    assert!(newest.contains("by_a") && !newest.contains("by_b"), "{newest}");
}

/// Two writers from one version at the same moment, each on its own connection: exactly one stores.
fn at_once(make: &(dyn Fn() -> Box<dyn Store + Send> + Sync)) {
    let mut first = make();
    seeded(&mut *first);
    let (read, a) = croquet_marked(&*first, "at_once_a");
    let (_, b) = croquet_marked(&*first, "at_once_b");
    drop(first);
    let barrier = std::sync::Barrier::new(2);
    let stored: Vec<bool> = std::thread::scope(|s| {
        let runs: Vec<_> = [&a, &b]
            .into_iter()
            .map(|scene| {
                let barrier = &barrier;
                s.spawn(move || {
                    let mut store = make();
                    barrier.wait();
                    save_scene(&mut *store, "Croquet", scene, None, Some(read)).is_ok()
                })
            })
            .collect();
        runs.into_iter().map(|r| r.join().unwrap()).collect()
    });
    assert_eq!(stored.iter().filter(|ok| **ok).count(), 1, "{stored:?}");
    let check = make();
    assert_eq!(check.history(Kind::Scene, "Croquet").unwrap().len(), 2);
}

macro_rules! with_two_clients {
    ($($behaviour:ident),* $(,)?) => {
        mod two_sqlite_clients {
            $(
                #[test]
                fn $behaviour() {
                    let dir = tempfile::tempdir().unwrap();
                    let path = dir.path().join("lib.db");
                    let mut a = animdb::db::SqliteStore::open(&path, true).unwrap();
                    let mut b = animdb::db::SqliteStore::open(&path, true).unwrap();
                    super::$behaviour(&mut a, &mut b);
                }
            )*
            #[test]
            fn at_once() {
                let dir = tempfile::tempdir().unwrap();
                let path = dir.path().join("lib.db");
                super::at_once(&|| Box::new(animdb::db::SqliteStore::open(&path, true).unwrap()));
            }
        }
        mod two_postgresql_clients {
            $(
                #[test]
                fn $behaviour() {
                    let Some(lib) = super::pg_lib() else { return };
                    let url = crate::common::pg::url_of(&lib.admin, &lib.name);
                    let mut a = animdb::db::postgres::PgStore::open(&url).unwrap();
                    let mut b = animdb::db::postgres::PgStore::open(&url).unwrap();
                    super::$behaviour(&mut a, &mut b);
                }
            )*
            #[test]
            fn at_once() {
                let Some(lib) = super::pg_lib() else { return };
                let url = crate::common::pg::url_of(&lib.admin, &lib.name);
                super::at_once(&|| Box::new(animdb::db::postgres::PgStore::open(&url).unwrap()));
            }
        }
    };
}

with_two_clients!(
    writers_of_different_names_both_store,
    of_two_writers_from_one_version_the_second_is_told_who_came_first
);

// --- A library copied between stores (`animdb db copy`) ----------------------------------------------

/// A library with something in every table: the sample, scenes of three versions, an attribute set
/// on a model and carried up, a weight changed, and a key whose object was removed.
fn rich(s: &mut dyn Store) {
    seeded(s);
    for mark in ["second", "third"] {
        let (read, scene) = croquet_marked(s, mark);
        save_scene(s, "Croquet", &scene, None, Some(read)).unwrap();
    }
    let dog = s.find(Some(Kind::Model), "dog").unwrap().unwrap();
    s.set_attribute(dog.id, "mood", Some("playful")).unwrap();
    s.set_weight("category", 2.5).unwrap();
    let (_, scene) = croquet_marked(s, "gone");
    save_scene(s, "gone", &scene, None, None).unwrap();
    s.set_attribute(s_find_scene(s, "gone"), "only_on_gone", Some("1")).unwrap();
    s.remove(Some(Kind::Scene), "gone").unwrap();
}

/// Every column of every table of an SQLite library, each table in a fixed order.
fn tables(s: &SqliteStore) -> Vec<(&'static str, Vec<Vec<rusqlite::types::Value>>)> {
    const TABLES: &[(&str, &str)] = &[
        ("object", "SELECT id, kind, name, version, latest, vrml, created, stored_by FROM object ORDER BY id"),
        ("contains", "SELECT parent, child, node FROM contains ORDER BY parent, child"),
        ("node", "SELECT object, idx, parent, type, def, name FROM node ORDER BY object, idx"),
        ("channel", "SELECT object, interpolator, kind, target, field, keys FROM channel ORDER BY object, rowid"),
        ("meta", "SELECT object, kind, live, key, text, num, origin, via FROM meta ORDER BY object, rowid"),
        ("meta_key", "SELECT key FROM meta_key ORDER BY key"),
        ("weight", "SELECT attribute, weight FROM weight ORDER BY attribute"),
    ];
    let conn = s.connection();
    TABLES
        .iter()
        .map(|(name, sql)| {
            let mut st = conn.prepare(sql).unwrap();
            let n = st.column_count();
            let rows = st
                .query_map([], |r| (0..n).map(|k| r.get::<_, rusqlite::types::Value>(k)).collect())
                .unwrap()
                .collect::<rusqlite::Result<Vec<Vec<_>>>>()
                .unwrap();
            (*name, rows)
        })
        .collect()
}

/// Every version of every object, as the store gives it (scene graph, channels, metadata in its
/// order, containment), with the weights and the attributes a query may name.
fn everything(s: &dyn Store) -> serde_json::Value {
    let mut objects = Vec::new();
    for o in s.list(None).unwrap() {
        for v in s.history(o.kind, &o.name).unwrap() {
            objects.push(serde_json::to_value(s.load(v.id).unwrap()).unwrap());
        }
    }
    serde_json::json!({ "objects": objects, "weights": s.weights().unwrap(), "attributes": s.attributes().unwrap() })
}

#[test]
fn a_library_copied_to_a_server_and_back_is_the_same_row_for_row() {
    let Some(mut server) = pg_lib() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut source = SqliteStore::open(&dir.path().join("source.db"), true).unwrap();
    rich(&mut source);
    let before = tables(&source);
    for (name, rows) in &before {
        assert!(!rows.is_empty(), "the source has rows in {name}");
    }
    let pg = server.store.as_mut().unwrap();
    let counts = copy::copy(&source, pg, false, &mut |_, _| ()).unwrap();
    assert_eq!(counts.versions, before[0].1.len());
    assert_eq!(counts.meta, before[4].1.len());
    assert!(counts.versions > counts.objects, "old versions are copied too");

    // On the server, every version of every object reads as it did from the file.
    assert_eq!(everything(pg), everything(&source));
    assert_eq!(ranked(pg), ranked(&source));

    // And back into a new file: every column of every row as it was.
    let mut back = SqliteStore::open(&dir.path().join("back.db"), true).unwrap();
    assert_eq!(copy::copy(pg, &mut back, false, &mut |_, _| ()).unwrap(), counts);
    let after = tables(&back);
    for ((name, want), (_, got)) in before.iter().zip(&after) {
        assert_eq!(got, want, "table {name}");
    }

    // Both copies go on as libraries: what is stored next gets an id of its own.
    for s in [pg as &mut dyn Store, &mut back] {
        let (read, scene) = croquet_marked(s, "after_the_copy");
        save_scene(s, "Croquet", &scene, None, Some(read)).unwrap();
        assert_eq!(s.history(Kind::Scene, "Croquet").unwrap().len(), 4);
        let copied = |r: &Vec<rusqlite::types::Value>| match r[0] {
            rusqlite::types::Value::Integer(id) => id,
            _ => panic!("an id that is not an integer"),
        };
        let greatest = before[0].1.iter().map(copied).max().unwrap();
        assert!(s_find_scene(s, "Croquet").0 > greatest);
    }
}

/// `s` seeded, with a weight of its own, and the sample library in a file of its own beside it.
fn seeded_beside_another(s: &mut dyn Store) -> (tempfile::TempDir, SqliteStore) {
    seeded(s);
    s.set_weight("size", 4.0).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut other = SqliteStore::open(&dir.path().join("other.db"), true).unwrap();
    seeded(&mut other);
    (dir, other)
}

fn a_copy_into_a_library_that_holds_objects_is_refused_and_changes_nothing(s: &mut dyn Store) {
    let (_dir, other) = seeded_beside_another(s);
    let before = everything(s);
    let e = copy::copy(&other, s, false, &mut |_, _| ()).unwrap_err().to_string();
    assert!(e.contains("holds 37 object versions already") && e.contains("nothing was copied"), "{e}");
    assert_eq!(everything(s), before);
    // Asked to replace them, it does: what it holds is the copy's, its weights too.
    copy::copy(&other, s, true, &mut |_, _| ()).unwrap();
    assert_ne!(everything(s), before);
    assert_eq!(everything(s), everything(&other));
}

fn a_restore_that_fails_part_way_leaves_the_library_as_it_was(s: &mut dyn Store) {
    let (_dir, source) = seeded_beside_another(s);
    let before = everything(s);
    {
        let mut restore = s.restore(true).unwrap();
        let mut rows = 0;
        let sent = source.dump(&mut |row| {
            rows += 1;
            // Past the objects, a metadata row of an object the copy never gave.
            if let copy::Row::Meta { entry, via, .. } = row {
                return restore.put(copy::Row::Meta { object: animdb::db::ObjectId(999_999), entry, via });
            }
            restore.put(row)
        });
        // Refused as it is put, or (a store that sends rows in chunks) as it is sent.
        let e = sent.and_then(|()| restore.commit()).unwrap_err();
        assert!(e.to_string().contains("999999"), "{e}");
        assert!(rows > 100);
    }
    // What it held, removed to be replaced, is there again; the objects sent before the bad row
    // and the weights cleared for the copy's are not kept.
    assert_eq!(everything(s), before);
    assert_eq!(s.list(None).unwrap().len(), 37);
    assert!(s.weights().unwrap().contains(&("size".to_string(), 4.0)));
}
