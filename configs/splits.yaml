# How the benchmark's songs were chosen; `python -m rp1m_bench.music.selection` rewrites
# configs/splits.yaml from music21's corpus and robopianist's pieces, deterministically.
#
# Rule, in short:
# - a chunk is *playable* when at MIN_PLAYABLE_SHARE of its sounding steps the keys split into a
#   left group and a right group of at most 5 keys each, each spanning at most MAX_HAND_SPAN
#   semitones (music written for people has the odd tenth), and it has at least MIN_STEPS steps
#   and MIN_NOTES strikes;
# - out-of-distribution: the solo piano works of the corpus (Mozart, Joplin, Chopin, C.P.E. Bach,
#   Clara Schumann, Schoenberg, Beach). Each piece's playable chunks are ranked by difficulty
#   (strikes per second plus how far the hands must travel, in keys per second); the hardest chunk
#   of every piece is taken, then the second-hardest chunks, hardest first, then the third, up to
#   20. No chunk of these pieces is ever in the training pool;
# - training pool: the first playable chunks (at most 2 per piece) of pieces from seven families
#   (robopianist's two pieces, Bach chorales, Palestrina, other Renaissance and medieval polyphony,
#   fiddle tunes, string quartets and trios, songs with accompaniment), sampled with a fixed seed to
#   family quotas, then interleaved family by family so that every prefix (12, 25, 50, 100, 150) is
#   a balanced mix. The first song is TwinkleTwinkleRousseau, the one with human fingering.
# The in-distribution evaluation set is train[:12]; subset N is train[:N].
subsets:
- 12
- 25
- 50
- 100
- 150
train:
- id: robopianist:TwinkleTwinkleRousseau#0
  family: robopianist
- id: music21:bach/bwv412#0
  family: chorale
- id: music21:palestrina/Gloria_69_c#0
  family: palestrina
- id: music21:trecento/PMFC_13_10-Gloria#0
  family: polyphony
- id: music21:ryansMammoth/AcaciaReel#0
  family: fiddle
- id: music21:beethoven/opus18no5#5
  family: chamber
- id: music21:schumann_robert/dichterliebe_no2#0
  family: song
- id: robopianist:NocturneRousseau#0
  family: robopianist
- id: music21:bach/bwv412#1
  family: chorale
- id: music21:palestrina/Gloria_69_c#1
  family: palestrina
- id: music21:trecento/PMFC_13_10-Gloria#1
  family: polyphony
- id: music21:ryansMammoth/AcaciaReel#1
  family: fiddle
- id: music21:beethoven/opus18no5#12
  family: chamber
- id: music21:schumann_robert/dichterliebe_no2#1
  family: song
- id: music21:bach/bwv245.17#0
  family: chorale
- id: music21:palestrina/Gloria_69_i#0
  family: palestrina
- id: music21:monteverdi/madrigal.3.13#0
  family: polyphony
- id: music21:ryansMammoth/ParnellAndIrelandJig#0
  family: fiddle
- id: music21:beethoven/opus59no3/movement2#0
  family: chamber
- id: music21:johnson_j_r/lift_every_voice#0
  family: song
- id: music21:bach/bwv328#0
  family: chorale
- id: music21:palestrina/Gloria_69_i#1
  family: palestrina
- id: music21:monteverdi/madrigal.3.13#1
  family: polyphony
- id: music21:ryansMammoth/ParnellAndIrelandJig#1
  family: fiddle
- id: music21:beethoven/opus59no3/movement2#1
  family: chamber
- id: music21:johnson_j_r/lift_every_voice#1
  family: song
- id: music21:bach/bwv328#1
  family: chorale
- id: music21:palestrina/Gloria_73_e#0
  family: palestrina
- id: music21:trecento/PMFC_24_5-Gloria_Spiritus_et_alme#0
  family: polyphony
- id: music21:ryansMammoth/AutographHornpipe#0
  family: fiddle
- id: music21:schumann_robert/opus41no1/movement3#0
  family: chamber
- id: music21:schubert/Lindenbaum#0
  family: song
- id: music21:bach/bwv245.28#0
  family: chorale
- id: music21:palestrina/Gloria_73_e#1
  family: palestrina
- id: music21:trecento/PMFC_24_5-Gloria_Spiritus_et_alme#1
  family: polyphony
- id: music21:ryansMammoth/AutographHornpipe#1
  family: fiddle
- id: music21:beethoven/opus59no3/movement4#0
  family: chamber
- id: music21:schubert/Lindenbaum#1
  family: song
- id: music21:bach/bwv245.28#1
  family: chorale
- id: music21:palestrina/Sanctus_09_c#0
  family: palestrina
- id: music21:trecento/PMFC_24_7-Gloria_Suscipe_trinitas#0
  family: polyphony
- id: music21:ryansMammoth/LincolnsHornpipe#0
  family: fiddle
- id: music21:beethoven/opus59no3/movement4#1
  family: chamber
- id: music21:handel/rinaldo/Lascia_chio_pianga#0
  family: song
- id: music21:bach/bwv11.6#0
  family: chorale
- id: music21:palestrina/Sanctus_09_c#1
  family: palestrina
- id: music21:trecento/PMFC_24_7-Gloria_Suscipe_trinitas#1
  family: polyphony
- id: music21:ryansMammoth/LincolnsHornpipe#1
  family: fiddle
- id: music21:haydn/opus1no1/movement4#0
  family: chamber
- id: music21:handel/rinaldo/Lascia_chio_pianga#1
  family: song
- id: music21:bach/bwv11.6#1
  family: chorale
- id: music21:palestrina/Credo_83_c#0
  family: palestrina
- id: music21:trecento/PMFC_06_Giovanni-02-Apress_un_fiume_a#0
  family: polyphony
- id: music21:ryansMammoth/PostHornReel#0
  family: fiddle
- id: music21:haydn/opus1no1/movement4#1
  family: chamber
- id: music21:webern/webern_dormi_jesu_op_16_no_2#0
  family: song
- id: music21:bach/bwv88.7#0
  family: chorale
- id: music21:palestrina/Credo_83_c#1
  family: palestrina
- id: music21:trecento/PMFC_06_Giovanni-02-Apress_un_fiume_a#1
  family: polyphony
- id: music21:ryansMammoth/PostHornReel#1
  family: fiddle
- id: music21:schumann_robert/opus41no1/movement5#12
  family: chamber
- id: music21:schumann_robert/opus48no2#0
  family: song
- id: music21:bach/bwv88.7#1
  family: chorale
- id: music21:palestrina/Sanctus_00_b#0
  family: palestrina
- id: music21:trecento/PMFC_06-Jacopo-02-Con-Gran-Furor#0
  family: polyphony
- id: music21:ryansMammoth/ButcherBoyJig#0
  family: fiddle
- id: music21:mozart/k156/movement2#0
  family: chamber
- id: music21:schumann_robert/opus48no2#1
  family: song
- id: music21:bach/bwv259#0
  family: chorale
- id: music21:palestrina/Sanctus_00_b#1
  family: palestrina
- id: music21:trecento/PMFC_06-Jacopo-02-Con-Gran-Furor#1
  family: polyphony
- id: music21:ryansMammoth/CaledonianLaddieHornpipe#0
  family: fiddle
- id: music21:mozart/k156/movement2#8
  family: chamber
- id: music21:liliuokalani/aloha_oe#0
  family: song
- id: music21:bach/bwv103.6#0
  family: chorale
- id: music21:palestrina/Kyrie_85#0
  family: palestrina
- id: music21:monteverdi/madrigal.3.2#0
  family: polyphony
- id: music21:ryansMammoth/CaledonianLaddieHornpipe#1
  family: fiddle
- id: music21:schumann_robert/opus41no1/movement4#2
  family: chamber
- id: music21:liliuokalani/aloha_oe#1
  family: song
- id: music21:bach/bwv103.6#1
  family: chorale
- id: music21:palestrina/Kyrie_85#1
  family: palestrina
- id: music21:monteverdi/madrigal.3.2#1
  family: polyphony
- id: music21:ryansMammoth/MrsMonroesJig#0
  family: fiddle
- id: music21:schumann_robert/opus41no1/movement4#4
  family: chamber
- id: music21:weber/concertino_clarinet#14
  family: song
- id: music21:bach/bwv154.8#0
  family: chorale
- id: music21:palestrina/Credo_31_f#0
  family: palestrina
- id: music21:monteverdi/madrigal.3.10#0
  family: polyphony
- id: music21:ryansMammoth/MrsMonroesJig#1
  family: fiddle
- id: music21:beethoven/opus132#8
  family: chamber
- id: music21:weber/concertino_clarinet#15
  family: song
- id: music21:bach/bwv127.5#0
  family: chorale
- id: music21:palestrina/Credo_31_f#1
  family: palestrina
- id: music21:monteverdi/madrigal.3.10#2
  family: polyphony
- id: music21:ryansMammoth/RandallsHornpipe#0
  family: fiddle
- id: music21:beethoven/opus132#24
  family: chamber
- id: music21:bach/bwv319#0
  family: chorale
- id: music21:palestrina/Sanctus_91#0
  family: palestrina
- id: music21:monteverdi/madrigal.3.5#0
  family: polyphony
- id: music21:ryansMammoth/RandallsHornpipe#1
  family: fiddle
- id: music21:schumann_robert/opus41no1/movement2#1
  family: chamber
- id: music21:bach/bwv413#1
  family: chorale
- id: music21:palestrina/Sanctus_91#1
  family: palestrina
- id: music21:monteverdi/madrigal.3.5#1
  family: polyphony
- id: music21:ryansMammoth/PaddyOnTheRailroadReel#0
  family: fiddle
- id: music21:schumann_robert/opus41no1/movement2#3
  family: chamber
- id: music21:bach/bwv413#2
  family: chorale
- id: music21:palestrina/Kyrie_75#0
  family: palestrina
- id: music21:monteverdi/madrigal.4.3#0
  family: polyphony
- id: music21:ryansMammoth/PaddyOnTheRailroadReel#1
  family: fiddle
- id: music21:schumann_clara/opus17/movement3#0
  family: chamber
- id: music21:bach/bwv368#0
  family: chorale
- id: music21:palestrina/Kyrie_75#1
  family: palestrina
- id: music21:monteverdi/madrigal.4.3#1
  family: polyphony
- id: music21:ryansMammoth/SumnersHornpipe#0
  family: fiddle
- id: music21:schumann_clara/opus17/movement3#8
  family: chamber
- id: music21:bach/bwv368#1
  family: chorale
- id: music21:palestrina/Benedictus_16#0
  family: palestrina
- id: music21:ryansMammoth/SumnersHornpipe#1
  family: fiddle
- id: music21:bach/bwv119.9#0
  family: chorale
- id: music21:palestrina/Benedictus_16#1
  family: palestrina
- id: music21:ryansMammoth/JacksonsRollingJig#0
  family: fiddle
- id: music21:bach/bwv119.9#1
  family: chorale
- id: music21:ryansMammoth/JacksonsRollingJig#1
  family: fiddle
- id: music21:bach/bwv391#0
  family: chorale
- id: music21:ryansMammoth/ShipsAreSailingReel#0
  family: fiddle
- id: music21:bach/bwv391#1
  family: chorale
- id: music21:ryansMammoth/ShipsAreSailingReel#1
  family: fiddle
- id: music21:bach/bwv298#0
  family: chorale
- id: music21:bach/bwv309#0
  family: chorale
- id: music21:bach/bwv309#1
  family: chorale
- id: music21:bach/bwv282#0
  family: chorale
- id: music21:bach/bwv282#1
  family: chorale
- id: music21:bach/bwv17.7#0
  family: chorale
- id: music21:bach/bwv17.7#1
  family: chorale
- id: music21:bach/bwv410#0
  family: chorale
- id: music21:bach/bwv156.6#0
  family: chorale
- id: music21:bach/bwv156.6#1
  family: chorale
- id: music21:bach/bwv288#0
  family: chorale
- id: music21:bach/bwv245.26#0
  family: chorale
- id: music21:bach/bwv245.26#1
  family: chorale
- id: music21:bach/bwv257#0
  family: chorale
- id: music21:bach/bwv257#1
  family: chorale
- id: music21:bach/bwv291#0
  family: chorale
- id: music21:bach/bwv149.7#0
  family: chorale
- id: music21:bach/bwv149.7#1
  family: chorale
- id: music21:bach/bwv846#0
  family: chorale
- id: music21:bach/bwv846#1
  family: chorale
- id: music21:bach/bwv286#0
  family: chorale
ood:
- id: music21:joplin/maple_leaf_rag#0
  difficulty: 98.49
- id: music21:joplin/maple_leaf_rag#2
  difficulty: 91.22
- id: music21:cpebach/h186#2
  difficulty: 86.41
- id: music21:cpebach/h186#1
  difficulty: 86.3
- id: music21:cpebach/h186#0
  difficulty: 83.51
- id: music21:schumann_clara/polonaise_op1n2#6
  difficulty: 82.08
- id: music21:schumann_clara/polonaise_op1n1#1
  difficulty: 72.32
- id: music21:schumann_clara/polonaise_op1n2#7
  difficulty: 71.18
- id: music21:schumann_clara/polonaise_op1n2#2
  difficulty: 65.59
- id: music21:schumann_clara/polonaise_op1n1#0
  difficulty: 58.27
- id: music21:schumann_clara/polonaise_op1n1#4
  difficulty: 57.54
- id: music21:chopin/mazurka06-2#0
  difficulty: 55.51
- id: music21:chopin/mazurka06-2#1
  difficulty: 54.04
- id: music21:chopin/mazurka06-2#2
  difficulty: 52.91
- id: music21:schumann_clara/polonaise_op1n4#0
  difficulty: 38.43
- id: music21:beach/prayer_of_a_tired_child#1
  difficulty: 35.65
- id: music21:schumann_clara/polonaise_op1n4#1
  difficulty: 35.05
- id: music21:beach/prayer_of_a_tired_child#0
  difficulty: 34.56
- id: music21:mozart/k545/movement1_exposition#0
  difficulty: 33.67
- id: music21:schoenberg/opus19/movement2#0
  difficulty: 20.24
